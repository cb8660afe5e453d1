#pragma once
/// \file Writes ROS1 bags (v2.0) holding dvs_msgs/EventArray, sensor_msgs/Imu and
/// geometry_msgs/PoseStamped messages, serialised by hand (no generated message headers), so that
/// Debian's `rosbag info` and python3-rosbag read them. Used by the simulator.

#include <memory>
#include <string>

#include "aquaev/core/types.hpp"

namespace aquaev::io {

/// A ROS1 bag being written; messages may come in any time order per topic.
class BagWriter {
 public:
  /// Creates (truncates) the bag at `path`; throws InputError if it cannot be created or when
  /// the program was built without rosbag support.
  explicit BagWriter(const std::string& path);
  ~BagWriter();  ///< closes the bag (errors are swallowed here; call close() to see them)
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  /// One dvs_msgs/EventArray message; header.stamp = message time = stamp_ns.
  void write_events(const std::string& topic, TimeNs stamp_ns, const EventArray& events, int width,
                    int height);
  /// One sensor_msgs/Imu message (orientation unknown: covariance[0] = -1), stamp = s.t_ns.
  void write_imu(const std::string& topic, const ImuSample& s);
  /// One geometry_msgs/PoseStamped message, stamp = p.t_ns.
  void write_pose(const std::string& topic, const PoseStamped& p,
                  const std::string& frame_id = "world");
  /// Writes the index and closes the file; further writes throw InputError.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// False when AquaEV was built without rosbag support (then BagWriter throws on construction).
bool bag_support_available();

}  // namespace aquaev::io
