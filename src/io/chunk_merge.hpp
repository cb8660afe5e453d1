#pragma once
/// \file Internal: the time-ordered merge of chunked recordings (ROS1 bags, MCAP files). A file is
/// a list of chunks, each with the time range of its messages; messages inside a chunk need not
/// be in time order and chunk ranges may overlap (a tool that wrote topic after topic). The merge
/// visits chunks by start time, loads one when the merge point reaches its start, sorts its
/// messages by time and merges the open chunks on a heap by (time, chunk order), so messages come
/// out in time order, ties in file order. Memory: the chunks whose ranges overlap the merge point.

#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "aquaev/core/types.hpp"

#include "bytes.hpp"

namespace aquaev::io::detail {

/// Where a chunk lies and the time range of its messages (32 B per chunk of the file).
struct ChunkRef {
  std::uint64_t pos = 0;  ///< byte offset of the chunk record in the file
  std::uint64_t len = 0;  ///< format-specific (e.g. bytes of it present in a cut file)
  TimeNs start = 0, end = 0;
  std::uint32_t messages = 0;  ///< messages it holds when known (to count a loss), else 0
  std::uint32_t flags = 0;     ///< format-specific
};

/// One loaded chunk: its bytes and its selected messages (time, connection, byte range in buf).
struct LoadedChunk {
  struct Entry {
    TimeNs t;
    std::uint32_t conn, off, len;
  };
  Bytes buf;
  std::vector<Entry> entries;
  std::size_t next = 0;
  std::size_t seq = 0;  ///< position in the chunk list (ties in file order)
  [[nodiscard]] TimeNs t() const { return entries[next].t; }
};

class ChunkMerge {
 public:
  /// Fills a LoadedChunk (buf, entries in any order) from a ChunkRef; may throw.
  using Loader = std::function<void(const ChunkRef&, LoadedChunk&)>;

  /// Takes the chunk list (any order; sorted here by start time, then position).
  explicit ChunkMerge(std::vector<ChunkRef> chunks) : chunks_(std::move(chunks)) {
    std::stable_sort(chunks_.begin(), chunks_.end(), [](const ChunkRef& a, const ChunkRef& b) {
      return a.start != b.start ? a.start < b.start : a.pos < b.pos;
    });
  }

  [[nodiscard]] const std::vector<ChunkRef>& chunks() const { return chunks_; }
  /// The most chunks held loaded at once so far.
  [[nodiscard]] std::size_t max_open() const { return max_open_; }

  /// The next message in time order: its entry and bytes (valid until the next call); false at
  /// the end. Exceptions of `load` pass through; that chunk is then skipped.
  bool next(const Loader& load, LoadedChunk::Entry& out, std::span<const std::uint8_t>& data) {
    // The chunk that held the previous message stays alive until now (data pointed into it).
    if (!open_.empty() && open_.back()->next == open_.back()->entries.size()) {
      recycle(std::move(open_.back()));
      open_.pop_back();
    }
    // Load every chunk that starts at or before the earliest pending message.
    while (next_chunk_ < chunks_.size() &&
           (open_.empty() || chunks_[next_chunk_].start <= open_.front()->t())) {
      auto c = std::make_unique<LoadedChunk>();
      if (!spare_.empty()) {
        c->buf = std::move(spare_.back());
        spare_.pop_back();
      }
      c->seq = next_chunk_++;
      load(chunks_[c->seq], *c);
      if (c->entries.empty()) {
        recycle(std::move(c));
        continue;
      }
      const auto by_time = [](const LoadedChunk::Entry& a, const LoadedChunk::Entry& b) {
        return a.t < b.t;
      };
      if (!std::is_sorted(c->entries.begin(), c->entries.end(), by_time))
        std::stable_sort(c->entries.begin(), c->entries.end(), by_time);
      open_.push_back(std::move(c));
      std::push_heap(open_.begin(), open_.end(), later);
      max_open_ = std::max(max_open_, open_.size());
    }
    if (open_.empty()) return false;
    std::pop_heap(open_.begin(), open_.end(), later);
    LoadedChunk& c = *open_.back();
    out = c.entries[c.next++];
    data = std::span<const std::uint8_t>(c.buf.data() + out.off, out.len);
    if (c.next < c.entries.size()) std::push_heap(open_.begin(), open_.end(), later);
    return true;
  }

 private:
  /// Heap order: the smallest (time, seq) on top.
  static bool later(const std::unique_ptr<LoadedChunk>& a, const std::unique_ptr<LoadedChunk>& b) {
    return a->t() != b->t() ? a->t() > b->t() : a->seq > b->seq;
  }
  void recycle(std::unique_ptr<LoadedChunk> c) {
    if (spare_.size() < 2) spare_.push_back(std::move(c->buf));
  }

  std::vector<ChunkRef> chunks_;
  std::size_t next_chunk_ = 0;
  std::vector<std::unique_ptr<LoadedChunk>> open_;  // a min-heap on the next message time
  std::vector<Bytes> spare_;
  std::size_t max_open_ = 0;
};

}  // namespace aquaev::io::detail
