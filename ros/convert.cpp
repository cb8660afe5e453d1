#include "convert.hpp"

#include <cstring>

#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include "aquaev/core/error.hpp"

namespace aquaev::ros1 {

ros::Time to_ros_time(std::int64_t t_ns) {
  if (t_ns < 0) throw InputError("a negative time cannot be a ROS time");
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(t_ns));
  return t;
}

geometry_msgs::Pose to_pose(const Eigen::Isometry3d& T_a_b) {
  geometry_msgs::Pose p;
  const Eigen::Vector3d t = T_a_b.translation();
  const Eigen::Quaterniond q = Eigen::Quaterniond(T_a_b.linear()).normalized();
  p.position.x = t.x();
  p.position.y = t.y();
  p.position.z = t.z();
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
  return p;
}

geometry_msgs::TransformStamped to_transform(const Eigen::Isometry3d& T_parent_child,
                                             std::int64_t t_ns, const std::string& parent,
                                             const std::string& child) {
  geometry_msgs::TransformStamped m;
  m.header.stamp = to_ros_time(t_ns);
  m.header.frame_id = parent;
  m.child_frame_id = child;
  const geometry_msgs::Pose p = to_pose(T_parent_child);
  m.transform.translation.x = p.position.x;
  m.transform.translation.y = p.position.y;
  m.transform.translation.z = p.position.z;
  m.transform.rotation = p.orientation;
  return m;
}

nav_msgs::Odometry to_odometry(const pipeline::LiveFrame& frame, const std::string& world,
                               const std::string& body) {
  nav_msgs::Odometry m;
  m.header.stamp = to_ros_time(frame.t_ns);
  m.header.frame_id = world;
  m.child_frame_id = body;
  m.pose.pose = to_pose(frame.T_w_b);
  if (frame.has_velocity) {
    m.twist.twist.linear.x = frame.v_b.x();
    m.twist.twist.linear.y = frame.v_b.y();
    m.twist.twist.linear.z = frame.v_b.z();
  }
  if (frame.has_rate) {
    m.twist.twist.angular.x = frame.omega_b.x();
    m.twist.twist.angular.y = frame.omega_b.y();
    m.twist.twist.angular.z = frame.omega_b.z();
  }
  // Row-major 6x6; no covariance: -1 in element 0 (sensor_msgs/Imu's "no estimate" marker; an
  // all-zero matrix would read as certainty to consumers that do not check; docs/ros.md).
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      m.pose.covariance[static_cast<std::size_t>(6 * i + j)] = frame.pose_covariance(i, j);
      m.twist.covariance[static_cast<std::size_t>(6 * i + j)] = frame.twist_covariance(i, j);
    }
  }
  if (!frame.has_pose_covariance) {
    m.pose.covariance.assign(0.0);
    m.pose.covariance[0] = -1.0;
  }
  if (!frame.has_twist_covariance) {
    m.twist.covariance.assign(0.0);
    m.twist.covariance[0] = -1.0;
  }
  return m;
}

sensor_msgs::Image to_image(const cv::Mat& image, std::int64_t t_ns, const std::string& frame) {
  namespace enc = sensor_msgs::image_encodings;
  sensor_msgs::Image m;
  m.header.stamp = to_ros_time(t_ns);
  m.header.frame_id = frame;
  if (image.empty()) return m;
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
    throw InputError("to_image: only 8-bit mono or BGR images are published");
  m.height = static_cast<std::uint32_t>(image.rows);
  m.width = static_cast<std::uint32_t>(image.cols);
  m.encoding = image.type() == CV_8UC1 ? enc::MONO8 : enc::BGR8;
  m.is_bigendian = 0;
  m.step = static_cast<std::uint32_t>(image.cols * image.elemSize());
  m.data.resize(static_cast<std::size_t>(m.step) * m.height);
  for (int r = 0; r < image.rows; ++r)
    std::memcpy(&m.data[static_cast<std::size_t>(r) * m.step], image.ptr(r), m.step);
  return m;
}

sensor_msgs::PointCloud2 to_point_cloud(const std::vector<pipeline::LiveMapPoint>& points,
                                        std::int64_t t_ns, const std::string& world) {
  sensor_msgs::PointCloud2 m;
  m.header.stamp = to_ros_time(t_ns);
  m.header.frame_id = world;
  sensor_msgs::PointCloud2Modifier mod(m);
  mod.setPointCloud2Fields(
      4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32, "z", 1,
      sensor_msgs::PointField::FLOAT32, "observations", 1, sensor_msgs::PointField::UINT32);
  mod.resize(points.size());
  m.height = 1;
  m.width = static_cast<std::uint32_t>(points.size());
  m.is_dense = true;
  sensor_msgs::PointCloud2Iterator<float> x(m, "x"), y(m, "y"), z(m, "z");
  sensor_msgs::PointCloud2Iterator<std::uint32_t> obs(m, "observations");
  for (const auto& p : points) {
    *x = p.x;
    *y = p.y;
    *z = p.z;
    *obs = p.observations;
    ++x;
    ++y;
    ++z;
    ++obs;
  }
  return m;
}

diagnostic_msgs::DiagnosticArray to_diagnostics(const std::string& name, pipeline::LiveState state,
                                                bool merged, std::int64_t t_ns,
                                                const KeyValues& values) {
  diagnostic_msgs::DiagnosticArray a;
  a.header.stamp = to_ros_time(t_ns);
  diagnostic_msgs::DiagnosticStatus s;
  s.name = name;
  s.hardware_id = "aquaev";
  switch (state) {
    case pipeline::LiveState::kTracking:
      s.level =
          merged ? diagnostic_msgs::DiagnosticStatus::WARN : diagnostic_msgs::DiagnosticStatus::OK;
      s.message = merged ? "tracking; behind: packets merged" : "tracking";
      break;
    case pipeline::LiveState::kInitializing:
      s.level = diagnostic_msgs::DiagnosticStatus::WARN;
      s.message = "initializing";
      break;
    case pipeline::LiveState::kLost:
      s.level = diagnostic_msgs::DiagnosticStatus::ERROR;
      s.message = "lost (re-initializing)";
      break;
  }
  for (const auto& [key, value] : values) {
    diagnostic_msgs::KeyValue k;
    k.key = key;
    k.value = value;
    s.values.push_back(k);
  }
  a.status.push_back(s);
  return a;
}

}  // namespace aquaev::ros1
