/// The ROS bag v2.0 record layout (http://wiki.ros.org/Bags/Format/2.0): after the line
/// "#ROSBAG V2.0\n" come records of <u32 header_len><header><u32 data_len><data>; a header is a
/// list of <u32 field_len><name>=<value>; field "op" says the record type. Everything is little
/// endian. This reader uses BAG_HEADER (0x03), CHUNK (0x05), CHUNK_INFO (0x06), CONNECTION
/// (0x07) and the MESSAGE_DATA records (0x02) inside chunks, and skips INDEX_DATA (0x04).
/// Without a usable index it scans the records from the start: CHUNK records (and the CONNECTION
/// records inside them), resynchronising on the next CHUNK record header after damaged bytes.

#include "aquaev/io/bag_reader.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"

#include "chunk_merge.hpp"
#include "decompress.hpp"
#include "le_bytes.hpp"
#include "posix_file.hpp"

namespace aquaev::io {

namespace {

using detail::ld32;
using detail::ld64;

constexpr std::size_t kMagicBytes = 13;  // "#ROSBAG V2.0\n"
constexpr std::uint8_t kOpMessage = 0x02, kOpBagHeader = 0x03, kOpChunk = 0x05, kOpChunkInfo = 0x06,
                       kOpConnection = 0x07;
/// A record header or connection header is a few hundred bytes (a message definition at most some
/// tens of kB); anything longer is corruption, not data.
constexpr std::uint32_t kMaxHeaderBytes = 16u << 20;
/// Format sanity bound on one decompressed chunk (rosbag writes 768 kB chunks; a chunk holds at
/// least one whole message). A larger size field is corruption.
constexpr std::uint64_t kMaxChunkBytes = 1ull << 30;
/// ChunkRef::flags: the file ends inside this chunk; ChunkRef::len is the data bytes present.
constexpr std::uint32_t kCutChunk = 1;
constexpr std::uint64_t kNotFound = std::numeric_limits<std::uint64_t>::max();

TimeNs ros_time(const std::uint8_t* p) {
  return static_cast<TimeNs>(ld32(p)) * kNsPerSecond + static_cast<TimeNs>(ld32(p + 4));
}

/// The value of field `name` in a record header, or nullopt; throws on a malformed header.
std::optional<std::span<const std::uint8_t>> field(std::span<const std::uint8_t> header,
                                                   std::string_view name) {
  std::size_t at = 0;
  while (at < header.size()) {
    if (header.size() - at < 4) throw std::runtime_error("header field length cut off");
    const std::uint32_t len = ld32(header.data() + at);
    at += 4;
    if (len > header.size() - at) throw std::runtime_error("header field runs past the header");
    const std::uint8_t* f = header.data() + at;
    const auto* eq = static_cast<const std::uint8_t*>(std::memchr(f, '=', len));
    if (eq == nullptr) throw std::runtime_error("header field without '='");
    const auto name_len = static_cast<std::size_t>(eq - f);
    if (name_len == name.size() && std::memcmp(f, name.data(), name_len) == 0)
      return std::span<const std::uint8_t>(eq + 1, len - name_len - 1);
    at += len;
  }
  return std::nullopt;
}

std::span<const std::uint8_t> need(std::span<const std::uint8_t> header, std::string_view name,
                                   std::size_t bytes = 0) {
  const auto v = field(header, name);
  if (!v) throw std::runtime_error(fmt::format("record without field '{}'", name));
  if (bytes != 0 && v->size() != bytes)
    throw std::runtime_error(
        fmt::format("field '{}' has {} bytes, not {}", name, v->size(), bytes));
  return *v;
}

std::uint8_t op_of(std::span<const std::uint8_t> header) { return need(header, "op", 1)[0]; }

std::string text(std::span<const std::uint8_t> v) {
  return {reinterpret_cast<const char*>(v.data()), v.size()};
}

/// Record framing inside a memory buffer: <u32 len><header><u32 len><data> at `at`.
struct Record {
  std::span<const std::uint8_t> header, data;
  std::size_t end = 0;
};
Record record_in(std::span<const std::uint8_t> buf, std::size_t at) {
  Record r;
  if (buf.size() - at < 4) throw std::runtime_error("record length cut off");
  const std::uint32_t hl = ld32(buf.data() + at);
  at += 4;
  if (hl > buf.size() - at || buf.size() - at - hl < 4)
    throw std::runtime_error("record header runs past the end");
  r.header = buf.subspan(at, hl);
  at += hl;
  const std::uint32_t dl = ld32(buf.data() + at);
  at += 4;
  if (dl > buf.size() - at) throw std::runtime_error("record data runs past the end");
  r.data = buf.subspan(at, dl);
  r.end = at + dl;
  return r;
}

/// A record's framing in the file.
struct FileRecord {
  std::uint64_t data_at = 0;
  std::uint32_t data_len = 0;
  [[nodiscard]] std::uint64_t end() const { return data_at + data_len; }
};

/// Reads the framing of the record at `off` and its header into `header`. Throws when the header
/// does not fit the file; the data may run past the end (the caller checks end()).
FileRecord read_record_header(const detail::PosixFile& f, std::uint64_t off,
                              std::vector<std::uint8_t>& header) {
  std::uint8_t len[4];
  if (f.size() < off || f.size() - off < 8)
    throw std::runtime_error(fmt::format("the file ends inside the record at byte {}", off));
  f.read_at(off, len, 4);
  const std::uint32_t hl = ld32(len);
  if (hl > kMaxHeaderBytes || off + 8 + hl > f.size())
    throw std::runtime_error(fmt::format("record at byte {} has a bad header length {}", off, hl));
  header.resize(hl);
  f.read_at(off + 4, header.data(), hl);
  f.read_at(off + 4 + hl, len, 4);
  return {off + 8 + hl, ld32(len)};
}

/// As read_record_header, but the data must lie inside the file.
FileRecord read_whole_record_header(const detail::PosixFile& f, std::uint64_t off,
                                    std::vector<std::uint8_t>& header) {
  const FileRecord r = read_record_header(f, off, header);
  if (r.end() > f.size())
    throw std::runtime_error(
        fmt::format("record at byte {} runs past the end of the file (truncated?)", off));
  return r;
}

/// True when `header` is a complete, well-formed CHUNK record header.
bool is_chunk_header(std::span<const std::uint8_t> header) {
  try {
    for (std::size_t at = 0; at < header.size();) {  // every field well-formed
      if (header.size() - at < 4) return false;
      const std::uint32_t len = ld32(header.data() + at);
      at += 4;
      if (len > header.size() - at || std::memchr(header.data() + at, '=', len) == nullptr)
        return false;
      at += len;
    }
    return op_of(header) == kOpChunk && field(header, "compression") &&
           field(header, "size").value_or(std::span<const std::uint8_t>{}).size() == 4;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

BagReader::BagReader(const std::string& path) : path_(path) {
  file_ = std::make_unique<detail::PosixFile>(path);
  file_size_ = file_->size();
  std::vector<detail::ChunkRef> chunks;
  try {
    char magic[kMagicBytes];
    if (file_size_ < kMagicBytes)
      throw InputError(fmt::format("{}: not a ROS1 bag (too short)", path));
    file_->read_at(0, magic, kMagicBytes);
    if (std::memcmp(magic, "#ROSBAG V2.0\n", kMagicBytes) != 0)
      throw InputError(fmt::format("{}: not a ROS bag v2.0", path));
    std::vector<std::uint8_t> header;
    FileRecord bag_header;
    try {
      bag_header = read_whole_record_header(*file_, kMagicBytes, header);
    } catch (const std::exception& e) {
      throw InputError(
          fmt::format("{}: the bag is cut off inside its header record ({}): it holds no data",
                      path, e.what()));
    }
    if (op_of(header) != kOpBagHeader)
      throw std::runtime_error("the first record is not the bag header");
    const std::uint64_t index_pos = ld64(need(header, "index_pos", 8).data());
    const std::uint32_t conn_count = ld32(need(header, "conn_count", 4).data());
    const std::uint32_t chunk_count = ld32(need(header, "chunk_count", 4).data());
    bool indexed = false;
    if (index_pos == 0 || index_pos >= file_size_) {
      recovery_.note(fmt::format(
          "no index (the bag was not closed or is cut off: index at byte {}, the file has {} "
          "bytes): read by scanning its chunks",
          index_pos, file_size_));
    } else {
      try {
        read_index(index_pos, conn_count, chunk_count, chunks);
        indexed = true;
      } catch (const std::exception& e) {
        recovery_.note(
            fmt::format("the index at byte {} is damaged ({}): read by scanning the chunks",
                        index_pos, e.what()));
        connections_.clear();
        chunks.clear();
      }
    }
    if (!indexed) {
      recovery_.scanned = true;
      begin_ns_ = end_ns_ = 0;
      scan(bag_header.end(), chunks);
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: not a readable ROS1 bag ({})", path, e.what()));
  }
  merge_ = std::make_unique<detail::ChunkMerge>(std::move(chunks));
}

BagReader::~BagReader() = default;

BagReader::BagReader(const BagReader& o, CloneTag)
    : path_(o.path_),
      file_(std::make_unique<detail::PosixFile>(o.path_)),
      file_size_(o.file_size_),
      connections_(o.connections_),
      merge_(std::make_unique<detail::ChunkMerge>(o.merge_->chunks())),
      begin_ns_(o.begin_ns_),
      end_ns_(o.end_ns_),
      recovery_(o.recovery_) {}

std::unique_ptr<BagReader> BagReader::clone() const {
  return std::unique_ptr<BagReader>(new BagReader(*this, CloneTag{}));
}

std::size_t BagReader::chunk_count() const { return merge_->chunks().size(); }
std::size_t BagReader::max_open_chunks() const { return merge_->max_open(); }

void BagReader::add_connection(std::span<const std::uint8_t> header,
                               std::span<const std::uint8_t> data) {
  BagConnection c;
  c.id = ld32(need(header, "conn", 4).data());
  c.topic = text(need(header, "topic"));
  c.type = text(need(data, "type"));
  c.md5 = text(need(data, "md5sum"));
  connections_.emplace(c.id, std::move(c));
}

void BagReader::read_index(std::uint64_t index_pos, std::uint32_t conn_count,
                           std::uint32_t chunk_count, std::vector<detail::ChunkRef>& chunks) {
  std::vector<std::uint8_t> header, data;
  std::uint32_t conns_seen = 0;
  bool any_time = false;
  for (std::uint64_t off = index_pos; off < file_size_;) {
    const FileRecord r = read_whole_record_header(*file_, off, header);
    if (r.data_len > kMaxHeaderBytes)
      throw std::runtime_error(fmt::format("index record at byte {} is too long", off));
    data.resize(r.data_len);
    file_->read_at(r.data_at, data.data(), r.data_len);
    const std::uint8_t op = op_of(header);
    if (op == kOpConnection) {
      add_connection(header, data);
      ++conns_seen;
    } else if (op == kOpChunkInfo) {
      const std::uint32_t n = ld32(need(header, "count", 4).data());
      if (data.size() / 8 < n) throw std::runtime_error("chunk info shorter than its count");
      detail::ChunkRef c;
      c.pos = ld64(need(header, "chunk_pos", 8).data());
      c.start = ros_time(need(header, "start_time", 8).data());
      c.end = ros_time(need(header, "end_time", 8).data());
      if (c.pos < kMagicBytes || c.pos >= index_pos)
        throw std::runtime_error(fmt::format("chunk info points at byte {}", c.pos));
      for (std::uint32_t i = 0; i < n; ++i) {
        const std::uint32_t count = ld32(data.data() + 8 * i + 4);
        c.messages += count;
        auto it = connections_.find(ld32(data.data() + 8 * i));
        if (it != connections_.end()) it->second.messages += count;
      }
      begin_ns_ = any_time ? std::min(begin_ns_, c.start) : c.start;
      end_ns_ = any_time ? std::max(end_ns_, c.end) : c.end;
      any_time = true;
      chunks.push_back(c);
    }
    off = r.end();
  }
  if (conns_seen < conn_count || chunks.size() < chunk_count) {
    throw std::runtime_error(fmt::format("it lists {} of {} connections and {} of {} chunks",
                                         conns_seen, conn_count, chunks.size(), chunk_count));
  }
}

std::uint64_t BagReader::find_chunk_record(std::uint64_t from) const {
  // A chunk header holds the field "op=\x05" (length 4); its record starts a few bytes earlier:
  // <u32 header_len> then the fields. Candidates are checked in memory (a block of the file with
  // kBack bytes before it), the rare long header through the file.
  static constexpr std::uint8_t kOpField[8] = {4, 0, 0, 0, 'o', 'p', '=', kOpChunk};
  constexpr std::size_t kBlock = 1 << 20, kBack = 256;
  std::vector<std::uint8_t> block, header;
  for (std::uint64_t pos = from; pos < file_size_; pos += kBlock) {
    const std::uint64_t lo = pos - std::min<std::uint64_t>(kBack, pos - from);
    const auto n = static_cast<std::size_t>(
        std::min<std::uint64_t>(pos + kBlock + sizeof kOpField, file_size_) - lo);
    block.resize(n);
    file_->read_at(lo, block.data(), n);
    const auto first = block.begin() + static_cast<std::ptrdiff_t>(pos - lo);
    for (auto it = first;; ++it) {
      it = std::search(it, block.end(), std::begin(kOpField), std::end(kOpField));
      if (it == block.end()) break;
      const auto hit = static_cast<std::size_t>(it - block.begin());
      if (lo + hit >= pos + kBlock) break;  // the next block finds it
      for (std::size_t p = hit >= 4 ? hit - 4 : 0;; --p) {
        const std::uint32_t hl = p + 4 <= n ? ld32(block.data() + p) : 0;
        if (lo + p >= from && hl >= 12 && hl <= kMaxHeaderBytes &&
            p + 4 + hl >= hit + sizeof kOpField) {
          bool ok = false;
          if (p + 4 + hl <= n) {
            ok = is_chunk_header(std::span<const std::uint8_t>(block.data() + p + 4, hl));
          } else {
            try {
              read_record_header(*file_, lo + p, header);
              ok = is_chunk_header(header);
            } catch (const std::exception&) {
            }
          }
          if (ok && lo + p + 8 + hl <= file_size_) return lo + p;
        }
        if (p == 0 || p + kBack <= hit || lo + p <= from) break;
      }
    }
  }
  return kNotFound;
}

void BagReader::scan(std::uint64_t from, std::vector<detail::ChunkRef>& chunks) {
  std::vector<std::uint8_t> header;
  detail::Bytes buf;
  std::map<std::uint32_t, std::uint64_t> counts;
  bool any_time = false;
  std::uint64_t off = from;
  const auto resync = [&](std::uint64_t bad, const std::string& why) {
    const std::uint64_t next = find_chunk_record(bad + 1);
    const std::uint64_t until = next == kNotFound ? file_size_ : next;
    recovery_.skipped_bytes += until - bad;
    ++recovery_.damaged_chunks;
    recovery_.note(fmt::format("bytes {}..{} are unreadable ({}): skipped", bad, until, why));
    return until;
  };
  while (off < file_size_) {
    FileRecord r;
    std::uint8_t op = 0;
    try {
      r = read_record_header(*file_, off, header);
      op = op_of(header);
    } catch (const std::exception& e) {
      const std::uint64_t next = find_chunk_record(off + 1);
      if (next == kNotFound && file_size_ - off < 8 + kMaxHeaderBytes) {
        // Most likely the file ends inside this record's header: a cut, not damage.
        recovery_.truncated = true;
        recovery_.skipped_bytes += file_size_ - off;
        recovery_.note(fmt::format("the file ends inside the record at byte {} ({} bytes)", off,
                                   file_size_ - off));
        break;
      }
      off = resync(off, e.what());
      continue;
    }
    const bool cut = r.end() > file_size_;
    if (op == kOpChunk) {
      detail::ChunkRef c;
      c.pos = off;
      if (cut) {
        c.flags = kCutChunk;
        c.len = file_size_ - r.data_at;
      }
      try {
        const std::size_t n = read_chunk(c, buf);
        const std::span<const std::uint8_t> all(buf.data(), n);
        bool any = false;
        for (std::size_t at = 0; at < n;) {
          Record rec;
          try {
            rec = record_in(all, at);
          } catch (const std::exception&) {
            if (cut) break;  // the last complete record before the cut
            throw;
          }
          const std::uint8_t rop = op_of(rec.header);
          if (rop == kOpConnection) {
            add_connection(rec.header, rec.data);
          } else if (rop == kOpMessage) {
            const TimeNs t = ros_time(need(rec.header, "time", 8).data());
            ++counts[ld32(need(rec.header, "conn", 4).data())];
            c.start = any ? std::min(c.start, t) : t;
            c.end = any ? std::max(c.end, t) : t;
            any = true;
            ++c.messages;
          }
          at = rec.end;
        }
        if (any) {
          begin_ns_ = any_time ? std::min(begin_ns_, c.start) : c.start;
          end_ns_ = any_time ? std::max(end_ns_, c.end) : c.end;
          any_time = true;
          chunks.push_back(c);
        }
        if (cut) {
          recovery_.truncated = true;
          recovery_.recovered_messages += c.messages;
          recovery_.note(fmt::format(
              "the file ends inside the chunk at byte {} ({} of its {} bytes are there): {} "
              "messages recovered from it",
              off, c.len, r.data_len, c.messages));
          break;
        }
      } catch (const std::exception& e) {
        if (cut) {
          recovery_.truncated = true;
          recovery_.skipped_bytes += file_size_ - off;
          recovery_.note(fmt::format(
              "the file ends inside the chunk at byte {} ({}): nothing recovered from it", off,
              e.what()));
          break;
        }
        off = resync(off, fmt::format("chunk: {}", e.what()));
        continue;
      }
    } else if (cut) {
      recovery_.truncated = true;
      recovery_.skipped_bytes += file_size_ - off;
      recovery_.note(fmt::format("the file ends inside a record (op {}) at byte {}", op, off));
      break;
    } else if (op == kOpConnection) {
      try {
        buf.resize(r.data_len);
        file_->read_at(r.data_at, buf.data(), r.data_len);
        add_connection(header, std::span<const std::uint8_t>(buf.data(), r.data_len));
      } catch (const std::exception& e) {
        off = resync(off, fmt::format("connection record: {}", e.what()));
        continue;
      }
    }
    off = r.end();
  }
  for (auto& [id, c] : connections_) {
    auto it = counts.find(id);
    c.messages = it == counts.end() ? 0 : it->second;
  }
}

std::size_t BagReader::read_chunk(const detail::ChunkRef& c, detail::Bytes& buf) {
  std::vector<std::uint8_t> header;
  const bool cut = (c.flags & kCutChunk) != 0;
  const FileRecord r = cut ? read_record_header(*file_, c.pos, header)
                           : read_whole_record_header(*file_, c.pos, header);
  if (op_of(header) != kOpChunk) throw std::runtime_error("not a chunk record");
  const std::string compression = text(need(header, "compression"));
  const std::uint32_t size = ld32(need(header, "size", 4).data());
  if (size > kMaxChunkBytes)
    throw std::runtime_error(fmt::format("chunk size {} is implausible", size));
  const std::size_t avail = cut ? static_cast<std::size_t>(c.len) : r.data_len;
  if (compression == "none") {
    if (size != r.data_len)
      throw std::runtime_error("uncompressed chunk whose size differs from its data");
    buf.resize(avail);
    file_->read_at(r.data_at, buf.data(), avail);
    return avail;
  }
  if (!detail::codec_available(compression) && compression != "bz2" && compression != "lz4")
    throw std::runtime_error(fmt::format("unknown chunk compression '{}'", compression));
  compressed_.resize(avail);
  file_->read_at(r.data_at, compressed_.data(), avail);
  return detail::decompress(compression, compressed_, buf, size, cut);
}

void BagReader::load(const detail::ChunkRef& c, detail::LoadedChunk& out) {
  std::uint64_t found = 0, unknown = 0, odd = 0;
  try {
    const std::size_t n = read_chunk(c, out.buf);
    const std::span<const std::uint8_t> all(out.buf.data(), n);
    for (std::size_t at = 0; at < n;) {
      Record r;
      try {
        r = record_in(all, at);
      } catch (const std::exception&) {
        if ((c.flags & kCutChunk) != 0) break;
        throw;
      }
      const std::uint8_t op = op_of(r.header);
      if (op == kOpMessage) {
        ++found;
        const std::uint32_t conn = ld32(need(r.header, "conn", 4).data());
        if (connections_.count(conn) == 0) {
          ++unknown;
        } else if (select_all_ || std::binary_search(selected_.begin(), selected_.end(), conn)) {
          out.entries.push_back({ros_time(need(r.header, "time", 8).data()), conn,
                                 static_cast<std::uint32_t>(r.data.data() - all.data()),
                                 static_cast<std::uint32_t>(r.data.size())});
        }
      } else if (op != kOpConnection) {
        ++odd;
      }
      at = r.end;
    }
  } catch (const std::exception& e) {
    out.entries.clear();
    ++recovery_.damaged_chunks;
    recovery_.lost_messages += c.messages;
    recovery_.note(fmt::format(
        "chunk at byte {} is damaged ({}): skipped{}", c.pos, e.what(),
        c.messages > 0 ? fmt::format(", {} messages lost", c.messages) : std::string()));
    return;
  }
  // Without checksums, damage inside a chunk that still parses shows as messages of unknown
  // connections, records of unexpected kinds, or fewer messages than the index lists.
  const std::uint64_t missing =
      (c.flags & kCutChunk) == 0 && c.messages > found ? c.messages - found : 0;
  const std::uint64_t lost = unknown + std::max(odd, missing);
  if (lost > 0) {
    recovery_.lost_messages += lost;
    recovery_.note(fmt::format(
        "chunk at byte {}: {} messages of unknown connections, {} records of unexpected kinds, "
        "{} of the {} messages its index lists missing: {} messages counted lost",
        c.pos, unknown, odd, missing, c.messages, lost));
  }
}

void BagReader::select(const std::vector<std::uint32_t>& conns) {
  select_all_ = false;
  selected_ = conns;
  std::sort(selected_.begin(), selected_.end());
}

bool BagReader::next(BagMessage& out) {
  detail::LoadedChunk::Entry e{};
  std::span<const std::uint8_t> data;
  if (!merge_->next([this](const detail::ChunkRef& c, detail::LoadedChunk& l) { load(c, l); }, e,
                    data))
    return false;
  out.conn = e.conn;
  out.t_ns = e.t;
  out.data = data;
  return true;
}

}  // namespace aquaev::io
