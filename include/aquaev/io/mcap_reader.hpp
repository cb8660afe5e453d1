#pragma once
/// \file A streaming reader for MCAP files (https://mcap.dev/spec), the default storage of rosbag2
/// since ROS 2 Iron, written from the specification (no mcap library).
///
/// Opening reads the header, the footer and the summary section (Schema, Channel, Chunk Index and
/// Statistics records). Without a summary (not written, or a file cut off before its end) or with
/// a damaged one, the data section is scanned once to list channels, chunks and messages outside
/// chunks. Playback visits the chunks by start time like the ROS1 reader
/// (aquaev/io/bag_reader.hpp): a chunk is read and decompressed (none, lz4 frame, zstd) when the
/// merge reaches it, its CRC is checked when stated, and messages come out in log-time order.
/// Memory: the open chunks plus 32 B per chunk. A damaged chunk is skipped and counted
/// (recovery()); a cut-off last chunk gives the messages it holds up to the cut.

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/io/recovery.hpp"

namespace aquaev::io {

namespace detail {
class ChunkMerge;
class PosixFile;
struct ChunkRef;
struct LoadedChunk;
template <class T>
struct DefaultInit;
}  // namespace detail

/// One Channel record with its Schema.
struct McapChannel {
  std::uint16_t id = 0;
  std::string topic, message_encoding;  ///< e.g. "/events", "cdr"
  std::string schema_name,
      schema_encoding;         ///< e.g. "event_camera_msgs/msg/EventPacket", "ros2msg"
  std::string schema;          ///< the schema text (ros2msg definition)
  std::uint64_t messages = 0;  ///< from the Statistics record or counted by the scan
};

/// One Message record; data points into the reader's chunk buffer (valid until next()).
struct McapMessage {
  std::uint16_t channel = 0;
  TimeNs log_time_ns = 0;
  std::span<const std::uint8_t> data;
};

class McapReader {
  struct CloneTag {};

 public:
  /// Throws InputError naming the file for a missing file, a file that is not MCAP or one cut
  /// before its first record; everything else is read around and reported in recovery().
  explicit McapReader(const std::string& path);
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;
  /// A second reader of the same file at its start, sharing what opening found (no second scan).
  [[nodiscard]] std::unique_ptr<McapReader> clone() const;

  [[nodiscard]] const std::map<std::uint16_t, McapChannel>& channels() const { return channels_; }
  [[nodiscard]] const std::string& profile() const { return profile_; }
  /// Earliest and latest message log time (Statistics, chunk indexes or the scan).
  [[nodiscard]] TimeNs begin_ns() const { return begin_ns_; }
  [[nodiscard]] TimeNs end_ns() const { return end_ns_; }
  /// True when channels().messages are known (a Statistics record with counts, or a scan).
  [[nodiscard]] bool counts_known() const { return counts_known_; }
  [[nodiscard]] std::size_t chunk_count() const;
  [[nodiscard]] std::size_t max_open_chunks() const;

  /// Only messages of these channels are returned (default: all). Call before next().
  void select(const std::vector<std::uint16_t>& channels);
  /// The next selected message in log-time order (ties in file order); false at the end.
  bool next(McapMessage& out);
  [[nodiscard]] const RecoveryReport& recovery() const { return recovery_; }

 private:
  McapReader(const McapReader& other, CloneTag);
  using Bytes = std::vector<std::uint8_t, detail::DefaultInit<std::uint8_t>>;
  bool read_summary(std::uint64_t data_start, std::vector<detail::ChunkRef>& chunks);
  void scan(std::uint64_t from, std::vector<detail::ChunkRef>& chunks);
  std::uint64_t resync(std::uint64_t from, std::uint64_t end) const;
  /// The decompressed records of a chunk or a run of records (what is there of a cut chunk).
  std::span<const std::uint8_t> read_records(const detail::ChunkRef& c, Bytes& buf);
  void load(const detail::ChunkRef& c, detail::LoadedChunk& out);
  void add_schema(std::span<const std::uint8_t> content);
  void add_channel(std::span<const std::uint8_t> content);

  std::string path_;
  std::unique_ptr<detail::PosixFile> file_;
  std::uint64_t file_size_ = 0;
  std::string profile_;
  struct Schema {
    std::string name, encoding, data;
  };
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, McapChannel> channels_;
  std::vector<bool> selected_;  // by channel id; empty = all
  std::unique_ptr<detail::ChunkMerge> merge_;
  std::vector<std::uint8_t> compressed_;
  TimeNs begin_ns_ = 0, end_ns_ = 0;
  bool counts_known_ = false;
  RecoveryReport recovery_;
};

}  // namespace aquaev::io
