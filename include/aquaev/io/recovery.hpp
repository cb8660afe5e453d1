#pragma once
/// \file What a reader of a chunked recording (ROS1 bag, MCAP, rosbag2 folder) found missing or
/// damaged and what it read anyway. An intact file gives an empty report.

#include <cstdint>
#include <string>
#include <vector>

namespace aquaev::io {

/// Losses and recoveries of one reader; counted, never silent.
struct RecoveryReport {
  bool scanned = false;    ///< the index / summary was missing or damaged: found by a linear scan
  bool truncated = false;  ///< the file ends inside a record (cut off)
  std::uint64_t damaged_chunks = 0;      ///< chunks (or records) skipped as unreadable
  std::uint64_t skipped_bytes = 0;       ///< bytes not read: damaged chunks, garbage, a cut tail
  std::uint64_t lost_messages = 0;       ///< messages an index lists in chunks that were skipped
  std::uint64_t recovered_messages = 0;  ///< messages read from a chunk the file ends inside
  std::vector<std::string> notes;        ///< one line per problem, for people (bounded)

  /// Nothing missing, damaged or cut (a scan of a valid file without an index is clean).
  [[nodiscard]] bool clean() const {
    return !truncated && damaged_chunks == 0 && skipped_bytes == 0 && lost_messages == 0 &&
           notes.empty();
  }
  /// Adds a note (at most 20 are kept; later ones are counted in the last note).
  void note(std::string text) {
    if (notes.size() < 20) {
      notes.push_back(std::move(text));
    } else if (notes.size() == 20) {
      notes.emplace_back("(more problems; only the first 20 are listed)");
    }
  }
  /// Adds another reader's report (a rosbag2 folder of several files).
  void merge(const RecoveryReport& o) {
    scanned = scanned || o.scanned;
    truncated = truncated || o.truncated;
    damaged_chunks += o.damaged_chunks;
    skipped_bytes += o.skipped_bytes;
    lost_messages += o.lost_messages;
    recovered_messages += o.recovered_messages;
    for (const auto& n : o.notes) note(n);
  }
};

}  // namespace aquaev::io
