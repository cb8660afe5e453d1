#pragma once
/// \file A streaming reader for ROS bag v2.0 files that needs no per-message index.
///
/// Opening reads the bag header record and the index section at its end (CONNECTION and
/// CHUNK_INFO records: topics, types, md5 sums, per-connection message counts, each chunk's
/// position and time range). Playback then visits chunks by start time, decompresses each
/// (none / bz2 / lz4 frame) when the merge reaches it, sorts that chunk's selected messages by
/// record time and merges the open chunks, so messages come out in record-time order as
/// rosbag::View gives them. Memory: the chunks whose time ranges overlap the current time (one or
/// two for recorded bags, more when a tool wrote topic after topic) plus 32 B per chunk.
///
/// A bag without a usable index (not closed, cut off by a power loss, index damaged) is read by a
/// linear scan of its chunks instead (each chunk is read twice: once to list connections and
/// times, once in playback); a chunk the file ends inside gives the messages it holds up to the
/// cut. A damaged chunk is skipped and counted (recovery()), never the end of the reading.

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

/// One CONNECTION record: a topic with its message type.
struct BagConnection {
  std::uint32_t id = 0;
  std::string topic, type, md5;
  std::uint64_t messages = 0;  ///< from the CHUNK_INFO records (or counted by the scan)
};

/// One MESSAGE_DATA record; data points into the reader's chunk buffer (valid until next()).
struct BagMessage {
  std::uint32_t conn = 0;
  TimeNs t_ns = 0;  ///< record time
  std::span<const std::uint8_t> data;
};

/// Sequential, time-ordered reading of a ROS bag v2.0. Throws InputError naming the file for a
/// missing file, a file that is not a bag, or a bag cut before its first chunk; everything else
/// (no index, damaged index, damaged or cut chunks) is read around and reported in recovery().
class BagReader {
  struct CloneTag {};

 public:
  explicit BagReader(const std::string& path);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;
  /// A second reader of the same bag at its start, sharing what opening found (no second scan).
  [[nodiscard]] std::unique_ptr<BagReader> clone() const;

  /// Every connection of the bag, by id.
  [[nodiscard]] const std::map<std::uint32_t, BagConnection>& connections() const {
    return connections_;
  }
  /// Earliest and latest record time over all chunks (0, 0 for a bag without messages).
  [[nodiscard]] TimeNs begin_ns() const { return begin_ns_; }
  [[nodiscard]] TimeNs end_ns() const { return end_ns_; }
  [[nodiscard]] std::size_t chunk_count() const;
  /// The most chunks held decompressed at once so far (memory is this times the chunk size).
  [[nodiscard]] std::size_t max_open_chunks() const;

  /// Only messages of these connections are returned (default: all). Call before next().
  void select(const std::vector<std::uint32_t>& conns);
  /// The next selected message in record-time order (ties in file order); false at the end.
  bool next(BagMessage& out);
  /// What was missing, damaged or cut and what was read anyway (grows during playback when a
  /// chunk turns out to be damaged).
  [[nodiscard]] const RecoveryReport& recovery() const { return recovery_; }

 private:
  BagReader(const BagReader& other, CloneTag);
  void read_index(std::uint64_t index_pos, std::uint32_t conn_count, std::uint32_t chunk_count,
                  std::vector<detail::ChunkRef>& chunks);
  void scan(std::uint64_t from, std::vector<detail::ChunkRef>& chunks);
  /// Decompresses the chunk (what is there of it, for a cut one) into buf; returns its size.
  std::size_t read_chunk(const detail::ChunkRef& c,
                         std::vector<std::uint8_t, detail::DefaultInit<std::uint8_t>>& buf);
  void load(const detail::ChunkRef& c, detail::LoadedChunk& out);
  void add_connection(std::span<const std::uint8_t> header, std::span<const std::uint8_t> data);
  std::uint64_t find_chunk_record(std::uint64_t from) const;

  std::string path_;
  std::unique_ptr<detail::PosixFile> file_;
  std::uint64_t file_size_ = 0;
  std::map<std::uint32_t, BagConnection> connections_;
  std::vector<std::uint32_t> selected_;  // sorted connection ids
  bool select_all_ = true;
  std::unique_ptr<detail::ChunkMerge> merge_;
  std::vector<std::uint8_t> compressed_;
  TimeNs begin_ns_ = 0, end_ns_ = 0;
  RecoveryReport recovery_;
};

}  // namespace aquaev::io
