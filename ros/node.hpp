#pragma once
/// \file The live ROS1 node, a thin layer over pipeline::LiveSession: raw event / IMU messages
/// (topic_tools::ShapeShifter) are handed over as bytes (decoded by the offline decoders and cut by
/// the offline Packetizer in the session); a processing thread takes each frame from the session
/// and publishes it. Topics, parameters and frames: docs/ros.md.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nav_msgs/Path.h>
#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/subscriber.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <topic_tools/shape_shifter.h>

#include "aquaev/pipeline/live_session.hpp"

#include "node_params.hpp"

namespace aquaev::ros1 {

class Node {
 public:
  /// Reads the parameters, configuration and calibration (InputError when one is bad), advertises
  /// the outputs, publishes the static camera transforms and subscribes to the inputs.
  Node(const ros::NodeHandle& nh, const ros::NodeHandle& private_nh);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  /// Starts the processing thread (callbacks run in the caller's spinner).
  void start();
  /// A fatal input error happened in a callback or in the processing thread.
  [[nodiscard]] bool failed() const { return failed_.load(); }
  [[nodiscard]] std::string error() const;
  /// Stops the subscriptions, cuts the packets still held, processes everything queued and writes
  /// the outputs (with ~out). Call once, after the spinner has stopped.
  void shutdown();

 private:
  void on_message(pipeline::LiveRole role, const topic_tools::ShapeShifter::ConstPtr& msg);
  void process_loop();
  void publish_pose(const pipeline::LiveFrame& f);
  void publish_extras(const pipeline::LiveFrame& f);
  void fail(const std::string& what);

  ros::NodeHandle nh_, pnh_;
  NodeParams params_;
  pipeline::LiveSession session_;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher odom_pub_, path_pub_, map_pub_, ts_left_pub_, ts_right_pub_, tracks_pub_,
      diag_pub_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  nav_msgs::Path path_;
  std::thread worker_;
  std::atomic<bool> failed_{false};
  std::atomic<bool> stop_{false};
  mutable std::mutex error_mutex_;
  std::string error_;
  std::vector<std::uint8_t> buffer_;  // a serialised message (callback thread)
  std::int64_t last_image_ns_ = 0, last_map_ns_ = 0, last_path_ns_ = 0, last_diag_ns_ = 0;
  bool shut_down_ = false;
};

}  // namespace aquaev::ros1
