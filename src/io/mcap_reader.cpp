/// MCAP (https://mcap.dev/spec): <magic><Header><data records...><DataEnd>[summary records]
/// [summary offset records]<Footer><magic>; a record is <u8 opcode><u64 content length><content>,
/// little endian; strings and byte arrays carry a u32 length, maps a u32 byte length.

#include "aquaev/io/mcap_reader.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string_view>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"

#include "chunk_merge.hpp"
#include "decompress.hpp"
#include "le_bytes.hpp"
#include "posix_file.hpp"

namespace aquaev::io {

namespace {

using detail::ld16;
using detail::ld32;
using detail::ld64;

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kDataEnd = 0x0F,
};
constexpr std::size_t kRecordHead = 9;     // opcode + u64 length
constexpr std::size_t kFooterRecord = 29;  // kRecordHead + 20
constexpr std::size_t kMessageHead = 22;   // channel, sequence, log_time, publish_time
constexpr std::size_t kChunkFixed = 28;    // start, end, uncompressed size, crc
/// Format sanity bounds: a decompressed chunk (writers default to 768 kB - 4 MB), a record read
/// whole (schema, channel, message outside a chunk), the summary section.
constexpr std::uint64_t kMaxChunkBytes = 1ull << 30;
constexpr std::uint64_t kMaxRecordBytes = 64ull << 20;
constexpr std::uint64_t kMaxSummaryBytes = 256ull << 20;
/// Messages outside chunks are grouped into runs of at most this many bytes.
constexpr std::uint64_t kRunBytes = 4ull << 20;
/// ChunkRef::flags. A chunk's ChunkRef::len is the record's byte length (opcode included) or,
/// for a cut chunk, the bytes of it in the file; a run's is its byte length.
constexpr std::uint32_t kRun = 1, kCut = 2;

TimeNs as_time(std::uint64_t t) { return static_cast<TimeNs>(t); }

/// A bounds-checked cursor over one record's content.
class Fields {
 public:
  Fields(std::span<const std::uint8_t> content, const char* what) : c_(content), what_(what) {}
  const std::uint8_t* take(std::uint64_t n) {
    if (n > c_.size() - at_)
      throw std::runtime_error(fmt::format("{} record cut short ({} bytes)", what_, c_.size()));
    const std::uint8_t* p = c_.data() + at_;
    at_ += static_cast<std::size_t>(n);
    return p;
  }
  std::uint16_t u16v() { return ld16(take(2)); }
  std::uint32_t u32v() { return ld32(take(4)); }
  std::uint64_t u64v() { return ld64(take(8)); }
  std::span<const std::uint8_t> bytes32() {
    const std::uint32_t n = u32v();
    return {take(n), n};
  }
  std::string str() {
    const auto b = bytes32();
    return {reinterpret_cast<const char*>(b.data()), b.size()};
  }

 private:
  std::span<const std::uint8_t> c_;
  std::size_t at_ = 0;
  const char* what_;
};

/// Calls f(opcode, content) for each record of a chunk's (or run's) records. With `cut`, a record
/// running past the end ends the walk (the file was cut there); otherwise it throws.
template <class F>
void walk(std::span<const std::uint8_t> recs, bool cut, F&& f) {
  for (std::size_t at = 0; at < recs.size();) {
    if (recs.size() - at < kRecordHead ||
        ld64(recs.data() + at + 1) > recs.size() - at - kRecordHead) {
      if (cut) return;
      throw std::runtime_error(fmt::format("record at offset {} runs past the chunk's end", at));
    }
    const std::uint8_t op = recs[at];
    const auto len = static_cast<std::size_t>(ld64(recs.data() + at + 1));
    f(op, recs.subspan(at + kRecordHead, len));
    at += kRecordHead + len;
  }
}

const char* op_name(std::uint8_t op) {
  switch (op) {
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kStatistics:
      return "Statistics";
    default:
      return "other";
  }
}

}  // namespace

McapReader::McapReader(const std::string& path) : path_(path) {
  file_ = std::make_unique<detail::PosixFile>(path);
  file_size_ = file_->size();
  std::vector<detail::ChunkRef> chunks;
  try {
    std::uint8_t head[sizeof kMagic + kRecordHead];
    if (file_size_ < sizeof kMagic)
      throw InputError(fmt::format("{}: not an MCAP file (too short)", path));
    file_->read_at(0, head, sizeof kMagic);
    if (std::memcmp(head, kMagic, sizeof kMagic) != 0)
      throw InputError(fmt::format("{}: not an MCAP file (no MCAP0 magic)", path));
    if (file_size_ < sizeof head)
      throw InputError(fmt::format("{}: the MCAP file is cut off inside its header", path));
    file_->read_at(0, head, sizeof head);
    const std::uint64_t hlen = ld64(head + sizeof kMagic + 1);
    if (head[sizeof kMagic] != kHeader || hlen > kMaxRecordBytes ||
        hlen > file_size_ - sizeof head) {
      throw InputError(fmt::format(
          "{}: the MCAP file is cut off inside its header record or does not start with one",
          path));
    }
    std::vector<std::uint8_t> content(hlen);
    file_->read_at(sizeof head, content.data(), content.size());
    profile_ = Fields(content, "Header").str();
    const std::uint64_t data_start = sizeof head + hlen;
    bool summary = false;
    try {
      summary = read_summary(data_start, chunks);
    } catch (const std::exception& e) {
      recovery_.note(fmt::format(
          "the summary section is damaged ({}): read by scanning the data section", e.what()));
      schemas_.clear();
      channels_.clear();
      chunks.clear();
      counts_known_ = false;
      begin_ns_ = end_ns_ = 0;
    }
    if (!summary) {
      recovery_.scanned = true;
      for (auto& [id, c] : channels_) c.messages = 0;
      scan(data_start, chunks);
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: not a readable MCAP file ({})", path, e.what()));
  }
  merge_ = std::make_unique<detail::ChunkMerge>(std::move(chunks));
}

McapReader::~McapReader() = default;

McapReader::McapReader(const McapReader& o, CloneTag)
    : path_(o.path_),
      file_(std::make_unique<detail::PosixFile>(o.path_)),
      file_size_(o.file_size_),
      profile_(o.profile_),
      schemas_(o.schemas_),
      channels_(o.channels_),
      merge_(std::make_unique<detail::ChunkMerge>(o.merge_->chunks())),
      begin_ns_(o.begin_ns_),
      end_ns_(o.end_ns_),
      counts_known_(o.counts_known_),
      recovery_(o.recovery_) {}

std::unique_ptr<McapReader> McapReader::clone() const {
  return std::unique_ptr<McapReader>(new McapReader(*this, CloneTag{}));
}

std::size_t McapReader::chunk_count() const { return merge_->chunks().size(); }
std::size_t McapReader::max_open_chunks() const { return merge_->max_open(); }

void McapReader::add_schema(std::span<const std::uint8_t> content) {
  Fields f(content, "Schema");
  const std::uint16_t id = f.u16v();
  Schema s;
  s.name = f.str();
  s.encoding = f.str();
  s.data = f.str();
  if (id == 0) return;  // id 0 is invalid; readers ignore it (spec)
  schemas_.emplace(id, std::move(s));
}

void McapReader::add_channel(std::span<const std::uint8_t> content) {
  Fields f(content, "Channel");
  McapChannel c;
  c.id = f.u16v();
  const std::uint16_t schema_id = f.u16v();
  c.topic = f.str();
  c.message_encoding = f.str();
  (void)f.bytes32();  // metadata (rosbag2: offered_qos_profiles)
  if (channels_.count(c.id) != 0) return;
  if (schema_id != 0) {
    auto it = schemas_.find(schema_id);
    if (it == schemas_.end())
      throw std::runtime_error(
          fmt::format("channel {} ({}) names schema {}, which no earlier record defines", c.id,
                      c.topic, schema_id));
    c.schema_name = it->second.name;
    c.schema_encoding = it->second.encoding;
    c.schema = it->second.data;
  }
  channels_.emplace(c.id, std::move(c));
}

bool McapReader::read_summary(std::uint64_t data_start, std::vector<detail::ChunkRef>& chunks) {
  std::uint8_t tail[kFooterRecord + sizeof kMagic];
  if (file_size_ < data_start + sizeof tail) {
    recovery_.note("no footer (the recording was cut off or not closed): read by scanning");
    return false;
  }
  const std::uint64_t footer_at = file_size_ - sizeof tail;
  file_->read_at(footer_at, tail, sizeof tail);
  if (std::memcmp(tail + kFooterRecord, kMagic, sizeof kMagic) != 0 || tail[0] != kFooter ||
      ld64(tail + 1) != 20) {
    recovery_.note("no footer (the recording was cut off or not closed): read by scanning");
    return false;
  }
  const std::uint64_t summary_start = ld64(tail + kRecordHead);
  const std::uint64_t offsets_start = ld64(tail + kRecordHead + 8);
  const std::uint32_t summary_crc = ld32(tail + kRecordHead + 16);
  if (summary_start == 0) return false;  // a valid file without a summary: scan
  if (summary_start < data_start || summary_start > footer_at)
    throw std::runtime_error(
        fmt::format("the footer points the summary at byte {}", summary_start));
  const std::uint64_t summary_end = offsets_start != 0 ? offsets_start : footer_at;
  if (summary_end < summary_start || summary_end > footer_at)
    throw std::runtime_error(
        fmt::format("the footer points the summary offsets at byte {}", offsets_start));
  if (footer_at - summary_start > kMaxSummaryBytes)
    throw std::runtime_error("the summary section is implausibly long");
  // The CRC covers the summary through the footer's summary_offset_start field.
  std::vector<std::uint8_t> sum(
      static_cast<std::size_t>(footer_at + kRecordHead + 16 - summary_start));
  file_->read_at(summary_start, sum.data(), sum.size());
  if (summary_crc != 0 && detail::crc32(sum) != summary_crc)
    throw std::runtime_error("the summary's CRC does not match");

  bool have_stats = false;
  std::uint64_t stats_messages = 0, stats_chunks = 0;
  walk(std::span<const std::uint8_t>(sum.data(),
                                     static_cast<std::size_t>(summary_end - summary_start)),
       false, [&](std::uint8_t op, std::span<const std::uint8_t> content) {
         if (op == kSchema) {
           add_schema(content);
         } else if (op == kChannel) {
           add_channel(content);
         } else if (op == kChunkIndex) {
           Fields f(content, "Chunk Index");
           detail::ChunkRef c;
           c.start = as_time(f.u64v());
           c.end = as_time(f.u64v());
           c.pos = f.u64v();
           c.len = f.u64v();
           if (c.pos < data_start || c.len < kRecordHead + kChunkFixed || c.len > summary_start ||
               c.pos > summary_start - c.len)
             throw std::runtime_error(
                 fmt::format("a chunk index points at bytes {}+{}", c.pos, c.len));
           chunks.push_back(c);
         } else if (op == kStatistics) {
           Fields f(content, "Statistics");
           stats_messages = f.u64v();
           f.take(2 + 4 + 4 + 4);  // schema, channel, attachment, metadata counts
           stats_chunks = f.u32v();
           begin_ns_ = as_time(f.u64v());
           end_ns_ = as_time(f.u64v());
           const auto counts = f.bytes32();
           if (counts.size() % 10 != 0) throw std::runtime_error("statistics counts cut short");
           for (std::size_t i = 0; i < counts.size(); i += 10) {
             auto it = channels_.find(ld16(counts.data() + i));
             if (it != channels_.end()) it->second.messages = ld64(counts.data() + i + 2);
           }
           counts_known_ = !counts.empty() || stats_messages == 0;
           have_stats = true;
         }
       });
  if (have_stats && stats_messages == 0) return true;  // nothing to read
  if (chunks.empty()) return false;  // messages outside chunks, or no chunk index: scan
  if (have_stats && stats_chunks != chunks.size())
    throw std::runtime_error(fmt::format("the statistics count {} chunks, the summary indexes {}",
                                         stats_chunks, chunks.size()));
  if (!have_stats) {
    begin_ns_ = chunks.front().start;
    end_ns_ = chunks.front().end;
    for (const auto& c : chunks) {
      begin_ns_ = std::min(begin_ns_, c.start);
      end_ns_ = std::max(end_ns_, c.end);
    }
  }
  return true;
}

std::uint64_t McapReader::resync(std::uint64_t from, std::uint64_t end) const {
  // The next offset that looks like a Chunk, a Message on a known channel followed by another
  // record, or the Data End record.
  constexpr std::size_t kBlock = 1 << 20, kLook = 64;
  std::vector<std::uint8_t> block;
  std::uint8_t next_head[kRecordHead];
  for (std::uint64_t pos = from; pos < end; pos += kBlock) {
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(kBlock + kLook, end - pos));
    block.resize(n);
    file_->read_at(pos, block.data(), n);
    for (std::size_t i = 0; i < std::min(kBlock, n); ++i) {
      const std::uint8_t op = block[i];
      if ((op != kChunk && op != kMessage && op != kDataEnd) || n - i < kRecordHead) continue;
      const std::uint64_t len = ld64(block.data() + i + 1);
      const std::uint64_t at = pos + i;
      if (len > end - at - kRecordHead) continue;
      if (op == kDataEnd) {
        if (len == 4) return at;
        continue;
      }
      if (op == kChunk) {
        if (len < kChunkFixed + 12 || n - i < kRecordHead + kChunkFixed + 4) continue;
        const std::uint8_t* c = block.data() + i + kRecordHead;
        const std::uint32_t comp_len = ld32(c + kChunkFixed);
        if (ld64(c + 16) > kMaxChunkBytes || comp_len > 4 ||
            n - i < kRecordHead + kChunkFixed + 4 + comp_len + 8)
          continue;
        const std::string_view comp(reinterpret_cast<const char*>(c + kChunkFixed + 4), comp_len);
        if (comp != "" && comp != "lz4" && comp != "zstd") continue;
        if (ld64(c + kChunkFixed + 4 + comp_len) == len - kChunkFixed - 4 - comp_len - 8) return at;
        continue;
      }
      // A message: a known channel, a plausible length, and a record (or the end) after it.
      if (len < kMessageHead || len > kMaxRecordBytes || n - i < kRecordHead + 2 ||
          channels_.count(ld16(block.data() + i + kRecordHead)) == 0)
        continue;
      const std::uint64_t after = at + kRecordHead + len;
      if (after == end) return at;
      if (end - after < kRecordHead) continue;
      file_->read_at(after, next_head, kRecordHead);
      const std::uint8_t nop = next_head[0];
      if (nop >= kHeader && nop <= kDataEnd && ld64(next_head + 1) <= end - after - kRecordHead)
        return at;
    }
  }
  return end;
}

void McapReader::scan(std::uint64_t from, std::vector<detail::ChunkRef>& chunks) {
  detail::FileWindow win(*file_);
  Bytes buf;
  std::map<std::uint16_t, std::uint64_t> counts;
  bool any_time = false;
  const auto seen = [&](detail::ChunkRef& c, TimeNs t) {
    c.start = c.messages == 0 ? t : std::min(c.start, t);
    c.end = c.messages == 0 ? t : std::max(c.end, t);
    ++c.messages;
    begin_ns_ = any_time ? std::min(begin_ns_, t) : t;
    end_ns_ = any_time ? std::max(end_ns_, t) : t;
    any_time = true;
  };
  detail::ChunkRef run;
  bool run_open = false;
  const auto flush = [&] {
    if (run_open && run.messages > 0) chunks.push_back(run);
    run_open = false;
  };
  const auto damaged = [&](std::uint64_t at, const std::string& why) {
    flush();
    const std::uint64_t next = resync(at + 1, file_size_);
    recovery_.skipped_bytes += next - at;
    ++recovery_.damaged_chunks;
    recovery_.note(fmt::format("bytes {}..{} are unreadable ({}): skipped", at, next, why));
    return next;
  };
  const auto count_message = [&](std::span<const std::uint8_t> content, detail::ChunkRef& c) {
    if (content.size() < kMessageHead) throw std::runtime_error("Message record cut short");
    const std::uint16_t ch = ld16(content.data());
    if (channels_.count(ch) == 0)
      throw std::runtime_error(fmt::format("message on channel {}, which no record defines", ch));
    ++counts[ch];
    seen(c, as_time(ld64(content.data() + 6)));
  };

  std::uint64_t off = from;
  while (off < file_size_) {
    if (file_size_ - off < kRecordHead) {
      flush();
      recovery_.truncated = true;
      recovery_.skipped_bytes += file_size_ - off;
      recovery_.note(fmt::format("the file ends inside a record at byte {}", off));
      break;
    }
    const auto head = win.get(off, kRecordHead);
    const std::uint8_t op = head[0];
    const std::uint64_t len = ld64(head.data() + 1);
    if (op == 0 || (op > kDataEnd && op < 0x80) || op == kHeader) {
      off = damaged(off, fmt::format("opcode {:#04x}", op));
      continue;
    }
    if (op == kFooter || op == kDataEnd) break;  // the data section is over
    if (len > file_size_ - off - kRecordHead) {
      flush();
      recovery_.truncated = true;
      if (op == kChunk) {
        detail::ChunkRef c;
        c.pos = off;
        c.len = file_size_ - off;
        c.flags = kCut;
        try {
          walk(read_records(c, buf), true, [&](std::uint8_t rop, std::span<const std::uint8_t> r) {
            if (rop == kSchema) add_schema(r);
            if (rop == kChannel) add_channel(r);
            if (rop == kMessage) count_message(r, c);
          });
        } catch (const std::exception& e) {
          recovery_.note(
              fmt::format("the chunk the file ends inside (byte {}): {}", off, e.what()));
        }
        if (c.messages > 0) chunks.push_back(c);
        recovery_.recovered_messages += c.messages;
        recovery_.note(fmt::format(
            "the file ends inside the chunk at byte {} ({} of its {} bytes are there): {} messages "
            "recovered from it",
            off, c.len, len + kRecordHead, c.messages));
      } else {
        recovery_.skipped_bytes += file_size_ - off;
        recovery_.note(
            fmt::format("the file ends inside a {} record at byte {}", op_name(op), off));
      }
      break;
    }
    const std::uint64_t next = off + kRecordHead + len;
    if (op == kSchema || op == kChannel || op == kMessage) {
      if (len > kMaxRecordBytes) {
        off = damaged(off, fmt::format("a {} record of {} bytes", op_name(op), len));
        continue;
      }
      if (!run_open || run.pos + run.len != off || run.len + kRecordHead + len > kRunBytes) {
        flush();
        run = detail::ChunkRef{};
        run.pos = off;
        run.flags = kRun;
        run_open = true;
      }
      try {
        const auto content = win.get(off + kRecordHead, static_cast<std::size_t>(len));
        if (op == kSchema) add_schema(content);
        if (op == kChannel) add_channel(content);
        if (op == kMessage) count_message(content, run);
      } catch (const std::exception& e) {
        off = damaged(off, e.what());
        continue;
      }
      run.len += kRecordHead + len;
    } else if (op == kChunk) {
      flush();
      detail::ChunkRef c;
      c.pos = off;
      c.len = kRecordHead + len;
      try {
        const std::map<std::uint16_t, std::uint64_t> before = counts;
        try {
          walk(read_records(c, buf), false, [&](std::uint8_t rop, std::span<const std::uint8_t> r) {
            if (rop == kSchema) add_schema(r);
            if (rop == kChannel) add_channel(r);
            if (rop == kMessage) count_message(r, c);
          });
        } catch (...) {
          counts = before;  // a damaged chunk counts nothing
          throw;
        }
      } catch (const std::exception& e) {
        // The framing held (the length fits the file): skip exactly this record. Resyncing
        // inside it could pick up its records without the CRC's protection.
        recovery_.skipped_bytes += next - off;
        ++recovery_.damaged_chunks;
        recovery_.note(fmt::format("the chunk at byte {} is damaged ({}): skipped", off, e.what()));
        off = next;
        continue;
      }
      if (c.messages > 0) chunks.push_back(c);
    } else {
      flush();  // message indexes, attachments, metadata, extensions: not needed
    }
    off = next;
  }
  flush();
  for (auto& [id, c] : channels_) {
    auto it = counts.find(id);
    c.messages = it == counts.end() ? 0 : it->second;
  }
  counts_known_ = true;
  if (!any_time) begin_ns_ = end_ns_ = 0;
}

std::span<const std::uint8_t> McapReader::read_records(const detail::ChunkRef& c, Bytes& buf) {
  if ((c.flags & kRun) != 0) {
    buf.resize(static_cast<std::size_t>(c.len));
    file_->read_at(c.pos, buf.data(), buf.size());
    return {buf.data(), buf.size()};
  }
  const bool cut = (c.flags & kCut) != 0;
  std::uint8_t h[kRecordHead + kChunkFixed + 4];
  if (c.len < sizeof h) throw std::runtime_error("the chunk record is cut off inside its header");
  file_->read_at(c.pos, h, sizeof h);
  const std::uint64_t len = ld64(h + 1);
  if (h[0] != kChunk) throw std::runtime_error("not a Chunk record");
  if (!cut && kRecordHead + len != c.len)
    throw std::runtime_error(
        fmt::format("the chunk's length {} differs from its index ({})", kRecordHead + len, c.len));
  const std::uint8_t* f = h + kRecordHead;
  const std::uint64_t size = ld64(f + 16);
  const std::uint32_t crc = ld32(f + 24);
  const std::uint32_t comp_len = ld32(f + kChunkFixed);
  if (size > kMaxChunkBytes)
    throw std::runtime_error(fmt::format("chunk size {} is implausible", size));
  if (comp_len > 64 || sizeof h + comp_len + 8 > c.len)
    throw std::runtime_error("the chunk's compression field is damaged or cut off");
  std::uint8_t rest[64 + 8];
  file_->read_at(c.pos + sizeof h, rest, comp_len + 8);
  const std::string codec(reinterpret_cast<const char*>(rest), comp_len);
  const std::uint64_t records_len = ld64(rest + comp_len);
  const std::uint64_t records_at = c.pos + sizeof h + comp_len + 8;
  if (records_len != len - kChunkFixed - 4 - comp_len - 8)
    throw std::runtime_error("the chunk's records length disagrees with its record length");
  const auto avail = static_cast<std::size_t>(
      cut ? std::min<std::uint64_t>(records_len, c.pos + c.len - records_at) : records_len);
  std::size_t n = 0;
  if (codec.empty()) {
    if (records_len != size)
      throw std::runtime_error("uncompressed chunk whose size differs from its records");
    buf.resize(avail);
    file_->read_at(records_at, buf.data(), avail);
    n = avail;
  } else {
    compressed_.resize(avail);
    file_->read_at(records_at, compressed_.data(), avail);
    n = detail::decompress(codec, compressed_, buf, static_cast<std::size_t>(size), cut);
  }
  const std::span<const std::uint8_t> recs(buf.data(), n);
  if (!cut && crc != 0 && detail::crc32(recs) != crc)
    throw std::runtime_error("the chunk's CRC does not match (damaged data)");
  return recs;
}

void McapReader::load(const detail::ChunkRef& c, detail::LoadedChunk& out) {
  std::uint64_t unknown = 0, odd = 0;
  try {
    const auto recs = read_records(c, out.buf);
    walk(recs, (c.flags & kCut) != 0, [&](std::uint8_t op, std::span<const std::uint8_t> r) {
      if (op == kSchema || op == kChannel) return;
      if (op != kMessage) {
        ++odd;
        return;
      }
      if (r.size() < kMessageHead) throw std::runtime_error("Message record cut short");
      const std::uint16_t ch = ld16(r.data());
      if (channels_.count(ch) == 0) {
        ++unknown;
        return;
      }
      if (!selected_.empty() && !selected_[ch]) return;
      out.entries.push_back({as_time(ld64(r.data() + 6)), ch,
                             static_cast<std::uint32_t>(r.data() + kMessageHead - out.buf.data()),
                             static_cast<std::uint32_t>(r.size() - kMessageHead)});
    });
  } catch (const std::exception& e) {
    out.entries.clear();
    ++recovery_.damaged_chunks;
    recovery_.lost_messages += c.messages;
    recovery_.note(fmt::format(
        "{} at byte {} (messages {}..{} ns) is damaged ({}): skipped{}",
        (c.flags & kRun) != 0 ? "the records" : "the chunk", c.pos, c.start, c.end, e.what(),
        c.messages > 0 ? fmt::format(", {} messages lost", c.messages) : std::string()));
    return;
  }
  if (unknown + odd > 0) {
    recovery_.lost_messages += unknown + odd;
    recovery_.note(fmt::format(
        "the chunk at byte {}: {} messages on unknown channels and {} records of unexpected kinds "
        "skipped (counted lost)",
        c.pos, unknown, odd));
  }
}

void McapReader::select(const std::vector<std::uint16_t>& channels) {
  selected_.assign(std::numeric_limits<std::uint16_t>::max() + 1, false);
  for (std::uint16_t c : channels) selected_[c] = true;
}

bool McapReader::next(McapMessage& out) {
  detail::LoadedChunk::Entry e{};
  std::span<const std::uint8_t> data;
  if (!merge_->next([this](const detail::ChunkRef& c, detail::LoadedChunk& l) { load(c, l); }, e,
                    data))
    return false;
  out.channel = static_cast<std::uint16_t>(e.conn);
  out.log_time_ns = e.t;
  out.data = data;
  return true;
}

}  // namespace aquaev::io
