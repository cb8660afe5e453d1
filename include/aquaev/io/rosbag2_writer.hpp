#pragma once
/// \file Writes rosbag2 folders without ROS2 (tests, benchmarks, fuzz seeds, converted data): a
/// folder with metadata.yaml and one storage file, MCAP (chunked or not, lz4 / zstd chunks, with
/// or without the summary section) or SQLite (rosbag2's tables, needs libsqlite3). Messages are
/// CDR (aquaev/io/cdr.hpp); their time in the bag is the header stamp unless given.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "aquaev/core/types.hpp"
#include "aquaev/io/ros_messages.hpp"

namespace aquaev::io {

struct Rosbag2WriterOptions {
  std::string storage = "mcap";   ///< mcap | sqlite3
  std::string chunk_compression;  ///< MCAP chunks: "" (none), "lz4", "zstd"
  std::uint64_t chunk_bytes =
      1 << 20;                      ///< MCAP: records per chunk before compression; 0 = no chunks
  bool summary = true;              ///< MCAP: write the summary section (indexes, statistics)
  bool metadata = true;             ///< write metadata.yaml (false: as a recording never closed)
  std::string message_compression;  ///< "" or "zstd" (rosbag2 compression_mode MESSAGE)
};

class Rosbag2Writer {
 public:
  /// Creates `folder` (it must not hold a bag already) and its storage file
  /// `<folder name>_0.mcap` / `.db3`. Throws InputError when it cannot.
  explicit Rosbag2Writer(const std::string& folder, Rosbag2WriterOptions options = {});
  ~Rosbag2Writer();  ///< closes (errors are swallowed: call close() to see them)
  Rosbag2Writer(const Rosbag2Writer&) = delete;
  Rosbag2Writer& operator=(const Rosbag2Writer&) = delete;

  /// dvs_msgs/msg/EventArray at bag time t_ns (header stamp = t_ns).
  void write_events(const std::string& topic, TimeNs t_ns, const EventArray& events, int width,
                    int height);
  /// event_camera_msgs/msg/EventPacket at bag time t_ns.
  void write_event_packet(const std::string& topic, TimeNs t_ns, const rosmsg::EventPacket& p);
  /// sensor_msgs/msg/Imu at bag time s.t_ns.
  void write_imu(const std::string& topic, const ImuSample& s);
  /// geometry_msgs/msg/PoseStamped at bag time p.t_ns.
  void write_pose(const std::string& topic, const PoseStamped& p);
  /// Any message: its ROS2 type name and CDR bytes.
  void write_raw(const std::string& topic, const std::string& type, TimeNs t_ns,
                 std::span<const std::uint8_t> cdr);
  /// Finishes the storage file (and metadata.yaml). Idempotent.
  void close();
  /// The storage file's path.
  [[nodiscard]] const std::string& file() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace aquaev::io
