#pragma once
/// \file ROS2 bags without ROS2: a rosbag2 folder (metadata.yaml + one or more storage files) or a
/// single storage file, storage `mcap` (aquaev/io/mcap_reader.hpp) or `sqlite3` (.db3, through
/// Debian's libsqlite3). Messages come out as the CDR bytes rosbag2 stored (decoded by
/// aquaev/io/cdr.hpp), in time order within each file, the files one after the other (rosbag2
/// splits a recording by time). Per-message zstd compression (compression_mode MESSAGE) is undone
/// here; whole-file compression (mode FILE) is an InputError that says how to undo it.
///
/// A folder without metadata.yaml (a recording that was never closed) is read from its storage
/// files, in the order of their split index, and recovery() says so; an MCAP file cut off is
/// scanned (see McapReader); a damaged SQLite file is read up to the damage.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/io/recovery.hpp"

namespace aquaev::io {

struct Rosbag2Topic {
  std::string name, type;            ///< e.g. "/events", "event_camera_msgs/msg/EventPacket"
  std::string serialization_format;  ///< "cdr" for ROS2 messages
  std::uint64_t messages = 0;        ///< from metadata.yaml or the storage; 0 when unknown
};

struct Rosbag2Message {
  std::uint32_t topic = 0;             ///< index into topics()
  TimeNs t_ns = 0;                     ///< receive time (rosbag2's timestamp / MCAP log time)
  std::span<const std::uint8_t> data;  ///< CDR bytes, valid until the next next()
};

namespace detail {
class Rosbag2Storage;
template <class T>
struct DefaultInit;
}  // namespace detail

class Rosbag2Reader {
  struct CloneTag {};

 public:
  /// `path`: a rosbag2 folder, its metadata.yaml, or one .mcap / .db3 file. Throws InputError
  /// naming the path when nothing readable is there.
  explicit Rosbag2Reader(const std::string& path);
  ~Rosbag2Reader();
  Rosbag2Reader(const Rosbag2Reader&) = delete;
  Rosbag2Reader& operator=(const Rosbag2Reader&) = delete;
  /// A second reader of the same bag at its start (no second scan of the first file).
  [[nodiscard]] std::unique_ptr<Rosbag2Reader> clone() const;

  [[nodiscard]] const std::vector<Rosbag2Topic>& topics() const { return topics_; }
  /// "mcap" or "sqlite3" (of the first file).
  [[nodiscard]] const std::string& storage() const { return storage_; }
  [[nodiscard]] const std::vector<std::string>& files() const { return files_; }
  /// Earliest and latest message time over all files.
  [[nodiscard]] TimeNs begin_ns() const { return begin_ns_; }
  [[nodiscard]] TimeNs end_ns() const { return end_ns_; }

  /// Only messages of these topics (indices into topics()) are returned (default: all).
  void select(const std::vector<std::uint32_t>& topics);
  bool next(Rosbag2Message& out);
  /// What was missing, damaged or cut, over every file opened so far.
  [[nodiscard]] RecoveryReport recovery() const;

 private:
  Rosbag2Reader(const Rosbag2Reader& other, CloneTag);
  void open_file(std::size_t i);
  void map_topics();
  void check_counts();

  std::string path_;
  std::vector<std::string> files_;
  std::string storage_;
  std::string compression_;  ///< per-message compression ("zstd") or ""
  std::vector<Rosbag2Topic> topics_;
  std::vector<bool> selected_;  // by topic index; empty = all
  std::unique_ptr<detail::Rosbag2Storage> current_;
  std::size_t current_index_ = 0;
  std::vector<std::int64_t> to_global_;  // the current file's topic ids -> topics() index, -1
  std::unique_ptr<std::vector<std::uint8_t, detail::DefaultInit<std::uint8_t>>> inflated_;
  TimeNs begin_ns_ = 0, end_ns_ = 0;
  RecoveryReport recovery_;               // of the files done and the folder itself
  RecoveryReport folder_notes_;           // the folder's own problems (missing files, no metadata)
  std::vector<std::uint64_t> delivered_;  // messages handed out per topic
};

/// True when this build reads rosbag2 SQLite (.db3) storage (Debian libsqlite3-dev).
bool rosbag2_sqlite_available();

}  // namespace aquaev::io
