/// The ROS bag v2.0 record layout (http://wiki.ros.org/Bags/Format/2.0): after the line
/// "#ROSBAG V2.0\n" come records of <u32 header_len><header><u32 data_len><data>; a header is a
/// list of <u32 field_len><name>=<value>; field "op" says the record type. Everything is little
/// endian. This reader uses BAG_HEADER (0x03), CHUNK (0x05), CHUNK_INFO (0x06), CONNECTION
/// (0x07) and the MESSAGE_DATA records (0x02) inside chunks, and skips INDEX_DATA (0x04).

#include "aquaev/io/bag_reader.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <optional>
#include <string_view>

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#if AQUAEV_IO_BZ2
#include <bzlib.h>
#endif
#if AQUAEV_IO_LZ4
#include <lz4frame.h>
#endif

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"

namespace aquaev::io {

namespace {

constexpr std::size_t kMagicBytes = 13;  // "#ROSBAG V2.0\n"
constexpr std::uint8_t kOpMessage = 0x02, kOpBagHeader = 0x03, kOpChunk = 0x05, kOpChunkInfo = 0x06,
                       kOpConnection = 0x07;
/// A record header or connection header is a few hundred bytes (a message definition at most some
/// tens of kB); anything longer is corruption, not data.
constexpr std::uint32_t kMaxHeaderBytes = 16u << 20;
/// Format sanity bound on one decompressed chunk (rosbag writes 768 kB chunks; a chunk holds at
/// least one whole message). A larger size field is corruption.
constexpr std::uint64_t kMaxChunkBytes = 1ull << 30;

std::uint32_t u32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
std::uint64_t u64(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}
TimeNs ros_time(const std::uint8_t* p) {
  return static_cast<TimeNs>(u32(p)) * kNsPerSecond + static_cast<TimeNs>(u32(p + 4));
}

/// The value of field `name` in a record header, or nullopt; throws on a malformed header.
std::optional<std::span<const std::uint8_t>> field(std::span<const std::uint8_t> header,
                                                   std::string_view name) {
  std::size_t at = 0;
  while (at < header.size()) {
    if (header.size() - at < 4) throw std::runtime_error("header field length cut off");
    const std::uint32_t len = u32(header.data() + at);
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
  const std::uint32_t hl = u32(buf.data() + at);
  at += 4;
  if (hl > buf.size() - at || buf.size() - at - hl < 4)
    throw std::runtime_error("record header runs past the end");
  r.header = buf.subspan(at, hl);
  at += hl;
  const std::uint32_t dl = u32(buf.data() + at);
  at += 4;
  if (dl > buf.size() - at) throw std::runtime_error("record data runs past the end");
  r.data = buf.subspan(at, dl);
  r.end = at + dl;
  return r;
}

}  // namespace

/// One chunk being merged: its decompressed bytes and its selected messages in time order.
struct BagReader::Open {
  struct Entry {
    TimeNs t;
    std::uint32_t conn, off, len;
  };
  std::vector<std::uint8_t> buf;
  std::vector<Entry> entries;
  std::size_t next = 0;
  std::size_t seq = 0;  // position in chunks_ (ties in file order)
  [[nodiscard]] TimeNs t() const { return entries[next].t; }
};

namespace {
/// Heap order: the smallest (time, seq) on top.
bool later(const std::unique_ptr<BagReader::Open>& a, const std::unique_ptr<BagReader::Open>& b) {
  return a->t() != b->t() ? a->t() > b->t() : a->seq > b->seq;
}

/// Reads exactly n bytes at off or throws (a short read means the file ends there).
void read_at(int fd, std::uint64_t off, void* dst, std::size_t n) {
  auto* p = static_cast<std::uint8_t*>(dst);
  while (n > 0) {
    const ssize_t got = ::pread(fd, p, n, static_cast<off_t>(off));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw std::runtime_error(fmt::format("read error: {}", std::strerror(errno)));
    if (got == 0)
      throw std::runtime_error(fmt::format("file ends inside a record at byte {}", off));
    p += got;
    off += static_cast<std::uint64_t>(got);
    n -= static_cast<std::size_t>(got);
  }
}

/// Reads the record at `off` of the file: its header into `header`, the data length into
/// `data_len`; returns the offset of its data.
std::uint64_t read_record_header(int fd, std::uint64_t off, std::uint64_t file_size,
                                 std::vector<std::uint8_t>& header, std::uint32_t& data_len) {
  std::uint8_t len[4];
  read_at(fd, off, len, 4);
  const std::uint32_t hl = u32(len);
  if (hl > kMaxHeaderBytes || off + 8 + hl > file_size)
    throw std::runtime_error(fmt::format("record at byte {} has a bad header length {}", off, hl));
  header.resize(hl);
  read_at(fd, off + 4, header.data(), hl);
  read_at(fd, off + 4 + hl, len, 4);
  data_len = u32(len);
  const std::uint64_t data_at = off + 8 + hl;
  if (data_at + data_len > file_size)
    throw std::runtime_error(
        fmt::format("record at byte {} runs past the end of the file (truncated?)", off));
  return data_at;
}
}  // namespace

BagReader::BagReader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw InputError(fmt::format("{}: cannot open ({})", path, std::strerror(errno)));
  try {
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode))
      throw InputError(fmt::format("{}: not a regular file", path));
    file_size_ = static_cast<std::uint64_t>(st.st_size);
    ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
    char magic[kMagicBytes];
    if (file_size_ < kMagicBytes)
      throw InputError(fmt::format("{}: not a ROS1 bag (too short)", path));
    read_at(fd_, 0, magic, kMagicBytes);
    if (std::memcmp(magic, "#ROSBAG V2.0\n", kMagicBytes) != 0)
      throw InputError(fmt::format("{}: not a ROS bag v2.0", path));
    std::vector<std::uint8_t> header;
    std::uint32_t data_len = 0;
    read_record_header(fd_, kMagicBytes, file_size_, header, data_len);
    if (op_of(header) != kOpBagHeader)
      throw std::runtime_error("the first record is not the bag header");
    const std::uint64_t index_pos = u64(need(header, "index_pos", 8).data());
    const std::uint32_t conn_count = u32(need(header, "conn_count", 4).data());
    const std::uint32_t chunk_count = u32(need(header, "chunk_count", 4).data());
    if (index_pos == 0 || index_pos >= file_size_) {
      throw InputError(fmt::format(
          "{}: the bag has no index (truncated or not closed: index at byte {}, file has {} "
          "bytes); `rosbag reindex` may repair it",
          path, index_pos, file_size_));
    }
    read_index(index_pos, conn_count, chunk_count);
  } catch (const InputError&) {
    ::close(fd_);
    throw;
  } catch (const std::exception& e) {
    ::close(fd_);
    throw InputError(fmt::format("{}: not a readable ROS1 bag ({})", path, e.what()));
  }
}

BagReader::~BagReader() {
  if (fd_ >= 0) ::close(fd_);
}

void BagReader::read_index(std::uint64_t index_pos, std::uint32_t conn_count,
                           std::uint32_t chunk_count) {
  std::vector<std::uint8_t> header, data;
  std::uint32_t data_len = 0;
  std::uint32_t conns_seen = 0;
  bool any_time = false;
  for (std::uint64_t off = index_pos; off < file_size_;) {
    const std::uint64_t data_at = read_record_header(fd_, off, file_size_, header, data_len);
    if (data_len > kMaxHeaderBytes)
      throw std::runtime_error(fmt::format("index record at byte {} is too long", off));
    data.resize(data_len);
    read_at(fd_, data_at, data.data(), data_len);
    const std::uint8_t op = op_of(header);
    if (op == kOpConnection) {
      BagConnection c;
      c.id = u32(need(header, "conn", 4).data());
      c.topic = text(need(header, "topic"));
      c.type = text(need(data, "type"));
      c.md5 = text(need(data, "md5sum"));
      connections_[c.id] = c;
      ++conns_seen;
    } else if (op == kOpChunkInfo) {
      const std::uint32_t n = u32(need(header, "count", 4).data());
      if (data.size() / 8 < n) throw std::runtime_error("chunk info shorter than its count");
      Chunk c{u64(need(header, "chunk_pos", 8).data()),
              ros_time(need(header, "start_time", 8).data()),
              ros_time(need(header, "end_time", 8).data())};
      if (c.pos < kMagicBytes || c.pos >= index_pos)
        throw std::runtime_error(fmt::format("chunk info points at byte {}", c.pos));
      for (std::uint32_t i = 0; i < n; ++i) {
        auto it = connections_.find(u32(data.data() + 8 * i));
        if (it != connections_.end()) it->second.messages += u32(data.data() + 8 * i + 4);
      }
      begin_ns_ = any_time ? std::min(begin_ns_, c.start) : c.start;
      end_ns_ = any_time ? std::max(end_ns_, c.end) : c.end;
      any_time = true;
      chunks_.push_back(c);
    }
    off = data_at + data_len;
  }
  if (conns_seen < conn_count || chunks_.size() < chunk_count) {
    throw InputError(fmt::format(
        "{}: the index lists {} of {} connections and {} of {} chunks (truncated?); `rosbag "
        "reindex` may repair it",
        path_, conns_seen, conn_count, chunks_.size(), chunk_count));
  }
  std::stable_sort(chunks_.begin(), chunks_.end(), [](const Chunk& a, const Chunk& b) {
    return a.start != b.start ? a.start < b.start : a.pos < b.pos;
  });
}

void BagReader::select(const std::vector<std::uint32_t>& conns) {
  select_all_ = false;
  selected_ = conns;
  std::sort(selected_.begin(), selected_.end());
}

std::unique_ptr<BagReader::Open> BagReader::open_chunk(const Chunk& c) {
  auto o = std::make_unique<Open>();
  if (!spare_.empty()) {
    o->buf = std::move(spare_.back());
    spare_.pop_back();
  }
  try {
    std::vector<std::uint8_t> header;
    std::uint32_t data_len = 0;
    const std::uint64_t data_at = read_record_header(fd_, c.pos, file_size_, header, data_len);
    if (op_of(header) != kOpChunk) throw std::runtime_error("not a chunk record");
    const std::string compression = text(need(header, "compression"));
    const std::uint32_t size = u32(need(header, "size", 4).data());
    if (size > kMaxChunkBytes)
      throw std::runtime_error(fmt::format("chunk size {} is implausible", size));
    if (compression == "none") {
      if (size != data_len)
        throw std::runtime_error("uncompressed chunk whose size differs from its data");
      o->buf.resize(size);
      read_at(fd_, data_at, o->buf.data(), size);
    } else {
      compressed_.resize(data_len);
      read_at(fd_, data_at, compressed_.data(), data_len);
      o->buf.resize(size);
      if (compression == "bz2") {
#if AQUAEV_IO_BZ2
        unsigned int got = size;
        const int rc =
            BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(o->buf.data()), &got,
                                       reinterpret_cast<char*>(compressed_.data()), data_len, 0, 0);
        if (rc != BZ_OK || got != size)
          throw std::runtime_error(fmt::format("bz2 chunk does not decompress (code {})", rc));
#else
        throw std::runtime_error("bz2-compressed chunk, but AquaEV was built without libbz2");
#endif
      } else if (compression == "lz4") {
#if AQUAEV_IO_LZ4
        LZ4F_dctx* ctx = nullptr;
        if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)))
          throw std::runtime_error("cannot create an LZ4 context");
        std::size_t src = 0, dst = 0, hint = 1;
        while (hint != 0) {
          std::size_t dst_n = size - dst, src_n = data_len - src;
          hint = LZ4F_decompress(ctx, o->buf.data() + dst, &dst_n, compressed_.data() + src, &src_n,
                                 nullptr);
          if (LZ4F_isError(hint) || (hint != 0 && dst_n == 0 && src_n == 0)) {
            LZ4F_freeDecompressionContext(ctx);
            throw std::runtime_error(
                fmt::format("lz4 chunk does not decompress ({})",
                            LZ4F_isError(hint) ? LZ4F_getErrorName(hint) : "data cut off"));
          }
          src += src_n;
          dst += dst_n;
        }
        LZ4F_freeDecompressionContext(ctx);
        if (dst != size) throw std::runtime_error("lz4 chunk decompresses to the wrong size");
#else
        throw std::runtime_error("lz4-compressed chunk, but AquaEV was built without liblz4");
#endif
      } else {
        throw std::runtime_error(fmt::format("unknown chunk compression '{}'", compression));
      }
    }
    // The chunk's records: CONNECTION copies (known from the index) and MESSAGE_DATA.
    const std::span<const std::uint8_t> all(o->buf);
    for (std::size_t at = 0; at < all.size();) {
      const Record r = record_in(all, at);
      if (op_of(r.header) == kOpMessage) {
        const std::uint32_t conn = u32(need(r.header, "conn", 4).data());
        if (select_all_ ? connections_.count(conn) != 0
                        : std::binary_search(selected_.begin(), selected_.end(), conn)) {
          o->entries.push_back({ros_time(need(r.header, "time", 8).data()), conn,
                                static_cast<std::uint32_t>(r.data.data() - all.data()),
                                static_cast<std::uint32_t>(r.data.size())});
        }
      }
      at = r.end;
    }
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: chunk at byte {}: {}", path_, c.pos, e.what()));
  }
  const auto by_time = [](const Open::Entry& a, const Open::Entry& b) { return a.t < b.t; };
  if (!std::is_sorted(o->entries.begin(), o->entries.end(), by_time))
    std::stable_sort(o->entries.begin(), o->entries.end(), by_time);
  return o;
}

bool BagReader::next(BagMessage& out) {
  // The chunk that held the previous message stays alive until now (out.data pointed into it).
  if (!open_.empty() && open_.back()->next == open_.back()->entries.size()) {
    if (spare_.size() < 2) spare_.push_back(std::move(open_.back()->buf));
    open_.pop_back();
  }
  // Open every chunk that starts at or before the earliest pending message.
  while (next_chunk_ < chunks_.size() &&
         (open_.empty() || chunks_[next_chunk_].start <= open_.front()->t())) {
    auto o = open_chunk(chunks_[next_chunk_]);
    o->seq = next_chunk_++;
    if (o->entries.empty()) {
      if (spare_.size() < 2) spare_.push_back(std::move(o->buf));
      continue;
    }
    open_.push_back(std::move(o));
    std::push_heap(open_.begin(), open_.end(), later);
    max_open_ = std::max(max_open_, open_.size());
  }
  if (open_.empty()) return false;
  std::pop_heap(open_.begin(), open_.end(), later);
  Open& o = *open_.back();
  const Open::Entry& e = o.entries[o.next++];
  out.conn = e.conn;
  out.t_ns = e.t;
  out.data = std::span<const std::uint8_t>(o.buf.data() + e.off, e.len);
  if (o.next < o.entries.size()) std::push_heap(open_.begin(), open_.end(), later);
  return true;
}

}  // namespace aquaev::io
