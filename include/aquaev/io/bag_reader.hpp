#pragma once
/// \file A streaming reader for ROS bag v2.0 files that needs no per-message index.
///
/// Opening reads the bag header record and the index section at its end (CONNECTION and
/// CHUNK_INFO records: topics, types, md5 sums, per-connection message counts, each chunk's
/// position and time range). Playback then visits chunks by start time, decompresses each
/// (none / bz2 / lz4 frame) when the merge reaches it, sorts that chunk's selected messages by
/// record time and merges the open chunks, so messages come out in record-time order as
/// rosbag::View gives them. Memory: the chunks whose time ranges overlap the current time (one or
/// two for recorded bags, more when a tool wrote topic after topic) plus 24 B per chunk.

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "aquaev/core/types.hpp"

namespace aquaev::io {

/// One CONNECTION record: a topic with its message type.
struct BagConnection {
  std::uint32_t id = 0;
  std::string topic, type, md5;
  std::uint64_t messages = 0;  ///< from the CHUNK_INFO records
};

/// One MESSAGE_DATA record; data points into the reader's chunk buffer (valid until next()).
struct BagMessage {
  std::uint32_t conn = 0;
  TimeNs t_ns = 0;  ///< record time
  std::span<const std::uint8_t> data;
};

/// Sequential, time-ordered reading of a closed (indexed) ROS bag v2.0. Throws InputError naming
/// the file for a missing file, a bag that is truncated or not closed, or a corrupt record.
class BagReader {
 public:
  explicit BagReader(const std::string& path);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  /// Every connection of the bag, by id.
  [[nodiscard]] const std::map<std::uint32_t, BagConnection>& connections() const {
    return connections_;
  }
  /// Earliest and latest record time over all chunks (0, 0 for a bag without messages).
  [[nodiscard]] TimeNs begin_ns() const { return begin_ns_; }
  [[nodiscard]] TimeNs end_ns() const { return end_ns_; }
  [[nodiscard]] std::size_t chunk_count() const { return chunks_.size(); }
  /// The most chunks held decompressed at once so far (memory is this times the chunk size).
  [[nodiscard]] std::size_t max_open_chunks() const { return max_open_; }

  /// Only messages of these connections are returned (default: all). Call before next().
  void select(const std::vector<std::uint32_t>& conns);
  /// The next selected message in record-time order (ties in file order); false at the end.
  bool next(BagMessage& out);

  struct Open;  ///< a chunk being merged (defined in bag_reader.cpp)

 private:
  struct Chunk {
    std::uint64_t pos;
    TimeNs start, end;
  };
  void read_index(std::uint64_t index_pos, std::uint32_t conn_count, std::uint32_t chunk_count);
  std::unique_ptr<Open> open_chunk(const Chunk& c);

  std::string path_;
  int fd_ = -1;
  std::uint64_t file_size_ = 0;
  std::map<std::uint32_t, BagConnection> connections_;
  std::vector<std::uint32_t> selected_;  // sorted connection ids
  bool select_all_ = true;
  std::vector<Chunk> chunks_;  // sorted by start time, then position
  std::size_t next_chunk_ = 0;
  std::vector<std::unique_ptr<Open>> open_;  // a min-heap on the next message time
  std::vector<std::vector<std::uint8_t>> spare_;
  std::vector<std::uint8_t> compressed_;
  TimeNs begin_ns_ = 0, end_ns_ = 0;
  std::size_t max_open_ = 0;
};

}  // namespace aquaev::io
