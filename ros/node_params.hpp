#pragma once
/// \file The node's private parameters (~name), read strictly: an unknown ~parameter or one of the
/// wrong type is an InputError, as an unknown key in the YAML configuration is (docs/ros.md).

#include <string>

#include <ros/node_handle.h>

#include "aquaev/pipeline/live_session.hpp"

namespace aquaev::ros1 {

struct NodeParams {
  /// ~config, ~calib (required), ~out, ~gt, ~left_topic, ~right_topic, ~imu_topic, ~no_imu,
  /// ~serial: as `aquaev run` takes them (pipeline/live_session.hpp).
  pipeline::LiveSettings live;
  std::string world_frame = "world", body_frame = "body";
  std::string cam0_frame = "cam0", cam1_frame = "cam1";
  /// Subscriber queues [messages]: ROS drops the oldest message when one is full (the node then
  /// counts the loss from header.seq), so they cover stalls of the node's input thread: 1000 event
  /// messages (several seconds at the usual 30-300 Hz) and 20000 IMU samples (20 s at 1 kHz).
  int queue_size = 1000;
  int imu_queue_size = 20000;
  double image_rate_hz = 10.0;       ///< time-surface and track images (0 = off)
  double map_rate_hz = 1.0;          ///< map point cloud (0 = off)
  double path_rate_hz = 2.0;         ///< nav_msgs/Path (0 = off)
  double diagnostics_rate_hz = 5.0;  ///< diagnostic_msgs/DiagnosticArray (0 = off)
  int path_max_poses = 5000;         ///< the published path is thinned beyond this
};

/// Reads the private parameters of this node; throws InputError naming the parameter when one is
/// unknown, of the wrong type or out of range, or when ~calib is missing.
NodeParams read_node_params(const ros::NodeHandle& private_nh);

}  // namespace aquaev::ros1
