#pragma once
/// \file AquaEV values as ROS1 messages (the only place the node builds messages). Frames and
/// conventions: docs/ros.md; T_a_b maps b into a, so a transform world -> body carries T_w_b.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <opencv2/core.hpp>
#include <ros/time.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include "aquaev/pipeline/live_session.hpp"

namespace aquaev::ros1 {

/// ROS time of a nanosecond stamp (non-negative).
ros::Time to_ros_time(std::int64_t t_ns);

/// geometry_msgs/Pose of T_a_b (position p_a_b, orientation q_a_b; fields x y z w).
geometry_msgs::Pose to_pose(const Eigen::Isometry3d& T_a_b);

/// A transform message parent -> child carrying T_parent_child.
geometry_msgs::TransformStamped to_transform(const Eigen::Isometry3d& T_parent_child,
                                             std::int64_t t_ns, const std::string& parent,
                                             const std::string& child);

/// nav_msgs/Odometry of a frame with a pose: pose T_w_b in `world`, twist in `body` (linear: the
/// body velocity when the estimator has one, i.e. with the IMU; angular: the packet's last gyro
/// sample minus the estimated bias, when there is one; 0 otherwise). Covariances row-major in the
/// messages' order (pose: x, y, z, rotation about the world's x, y, z; twist: body frame) from
/// the frame's; without one, element 0 is -1 and the rest 0 (docs/ros.md).
nav_msgs::Odometry to_odometry(const pipeline::LiveFrame& frame, const std::string& world,
                               const std::string& body);

/// sensor_msgs/Image of a CV_8UC1 (mono8) or CV_8UC3 (bgr8) image.
sensor_msgs::Image to_image(const cv::Mat& image, std::int64_t t_ns, const std::string& frame);

/// sensor_msgs/PointCloud2 of the map: float32 x, y, z [m] in `world`, uint32 observations.
sensor_msgs::PointCloud2 to_point_cloud(const std::vector<pipeline::LiveMapPoint>& points,
                                        std::int64_t t_ns, const std::string& world);

/// Key/values of a diagnostic status.
using KeyValues = std::vector<std::pair<std::string, std::string>>;

/// diagnostic_msgs/DiagnosticArray with one status named `name`: level OK while tracking, WARN
/// while initialising or when the last frame was merged, ERROR when the estimator is lost.
diagnostic_msgs::DiagnosticArray to_diagnostics(const std::string& name, pipeline::LiveState state,
                                                bool merged, std::int64_t t_ns,
                                                const KeyValues& values);

}  // namespace aquaev::ros1
