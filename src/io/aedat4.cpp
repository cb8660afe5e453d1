/// AEDAT 4.0 reader (see aquaev/io/aedat4.hpp): the IOHeader, the infoNode XML, packets with
/// LZ4 (frame format) or Zstandard compression, and a bounds-checked FlatBuffers table reader for
/// the four packet schemas (EventPacket, IMUPacket, TriggerPacket, FileDataTable).

#include "aquaev/io/aedat4.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"

#if AQUAEV_IO_LZ4
#include <lz4frame.h>
#endif
#if AQUAEV_IO_ZSTD
#include <zstd.h>
#endif

namespace aquaev::io::aedat4 {

namespace {

constexpr std::string_view kMagic = "#!AER-DAT4.0\r\n";
constexpr std::uint64_t kMaxHeaderBytes = 64 << 20;  // the IOHeader (XML) sanity bound
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr std::int64_t kMaxUs = std::numeric_limits<TimeNs>::max() / 1000;

/// A bounds-checked view of one FlatBuffer: every offset and length is checked before use
/// (64-bit arithmetic, no overflow), so malformed bytes give InputError, never a wild read.
class FlatBuffer {
 public:
  struct Table {
    std::uint64_t pos = 0, vt = 0;
    std::uint16_t vt_len = 0, len = 0;
  };

  FlatBuffer(std::span<const std::uint8_t> b, const char* what)
      : b_(b.data()), n_(b.size()), what_(what) {}

  [[noreturn]] void bad(const char* why) const {
    throw InputError(fmt::format("malformed {} FlatBuffer ({} bytes): {}", what_, n_, why));
  }
  void need(std::uint64_t at, std::uint64_t len) const {
    if (at > n_ || len > n_ - at) bad("an offset or length points outside the buffer");
  }
  template <class T>
  T load(std::uint64_t at) const {
    need(at, sizeof(T));
    T v;
    std::memcpy(&v, b_ + at, sizeof(T));
    return v;
  }
  /// The table at `pos`: its vtable must lie inside the buffer, the fields inside the table.
  [[nodiscard]] Table table(std::uint64_t pos) const {
    Table t;
    t.pos = pos;
    const auto so = static_cast<std::int64_t>(load<std::int32_t>(pos));
    const auto vt = static_cast<std::int64_t>(pos) - so;
    if (vt < 0 || static_cast<std::uint64_t>(vt) > n_) bad("a vtable outside the buffer");
    t.vt = static_cast<std::uint64_t>(vt);
    t.vt_len = load<std::uint16_t>(t.vt);
    t.len = load<std::uint16_t>(t.vt + 2);
    if (t.vt_len < 4 || t.vt_len % 2 != 0) bad("a vtable of impossible size");
    need(t.vt, t.vt_len);
    if (t.len < 4) bad("a table of impossible size");
    need(t.pos, t.len);
    return t;
  }
  /// The root table (after the root offset).
  [[nodiscard]] Table root() const { return table(load<std::uint32_t>(0)); }
  /// Where field `i` of `t` is (nullopt when absent: the default applies).
  [[nodiscard]] std::optional<std::uint64_t> field(const Table& t, int i,
                                                   std::uint64_t bytes) const {
    const std::uint64_t slot = 4 + 2 * static_cast<std::uint64_t>(i);
    if (slot + 2 > t.vt_len) return std::nullopt;
    const std::uint16_t off = load<std::uint16_t>(t.vt + slot);
    if (off == 0) return std::nullopt;
    if (off < 4 || off + bytes > t.len) bad("a field outside its table");
    return t.pos + off;
  }
  template <class T>
  T scalar(const Table& t, int i, T def) const {
    const auto at = field(t, i, sizeof(T));
    return at ? load<T>(*at) : def;
  }
  /// A vector field: (first element, count); every element of `elem_bytes` lies in the buffer.
  [[nodiscard]] std::pair<std::uint64_t, std::uint64_t> vec(const Table& t, int i,
                                                            std::uint64_t elem_bytes) const {
    const auto at = field(t, i, 4);
    if (!at) return {0, 0};
    const std::uint64_t v = *at + load<std::uint32_t>(*at);
    const std::uint64_t count = load<std::uint32_t>(v);
    const std::uint64_t first = v + 4;
    if (count > (n_ - first) / elem_bytes) bad("a vector longer than its buffer");
    return {first, count};
  }
  /// Element k of a vector of tables starting at `first`.
  [[nodiscard]] Table table_in_vector(std::uint64_t first, std::uint64_t k) const {
    const std::uint64_t at = first + 4 * k;
    return table(at + load<std::uint32_t>(at));
  }
  [[nodiscard]] std::string_view str(const Table& t, int i) const {
    const auto [first, n] = vec(t, i, 1);
    return {reinterpret_cast<const char*>(b_ + first), static_cast<std::size_t>(n)};
  }

 private:
  const std::uint8_t* b_;
  std::uint64_t n_;
  const char* what_;
};

/// The FlatBuffer inside a size-prefixed body; checks the file identifier when there is one.
std::span<const std::uint8_t> size_prefixed(std::span<const std::uint8_t> body,
                                            std::string_view type) {
  if (body.size() < 8) {
    throw InputError(
        fmt::format("a {}-byte packet body is too short for a FlatBuffer", body.size()));
  }
  std::uint32_t n;
  std::memcpy(&n, body.data(), 4);
  if (n > body.size() - 4) {
    throw InputError(fmt::format("the FlatBuffer size prefix {} exceeds the {} bytes decoded", n,
                                 body.size() - 4));
  }
  const auto fb = body.subspan(4, n);
  if (type.size() == 4 && fb.size() >= 8) {
    const auto* id = reinterpret_cast<const char*>(fb.data() + 4);
    bool letters = true;
    for (int k = 0; k < 4; ++k) letters = letters && id[k] >= 'A' && id[k] <= 'Z';
    if (letters && std::string_view(id, 4) != type) {
      throw InputError(fmt::format("the packet holds '{}' data but its stream is '{}'",
                                   std::string_view(id, 4), type));
    }
  }
  return fb;
}

/// One value of an XML attribute in a tag: name="value".
std::optional<std::string_view> xml_attr(std::string_view tag, std::string_view name) {
  const std::string key = std::string(name) + "=\"";
  std::size_t at = 0;
  for (;;) {
    at = tag.find(key, at);
    if (at == std::string_view::npos) return std::nullopt;
    if (at == 0 || tag[at - 1] == ' ' || tag[at - 1] == '\t' || tag[at - 1] == '\n') break;
    at += key.size();
  }
  const std::size_t b = at + key.size();
  const std::size_t e = tag.find('"', b);
  if (e == std::string_view::npos) return std::nullopt;
  return tag.substr(b, e - b);
}

/// The value of `<attr key="K" ...>V</attr>` for key K in `xml` (first occurrence).
std::optional<std::string_view> attr_value(std::string_view xml, std::string_view key) {
  std::size_t p = 0;
  while ((p = xml.find("<attr", p)) != std::string_view::npos) {
    const std::size_t close = xml.find('>', p);
    if (close == std::string_view::npos) return std::nullopt;
    const std::string_view tag = xml.substr(p, close - p);
    p = close + 1;
    if (xml_attr(tag, "key") != key) continue;
    const std::size_t end = xml.find("</attr>", p);
    if (end == std::string_view::npos) return std::nullopt;
    return xml.substr(p, end - p);
  }
  return std::nullopt;
}

int parse_int(std::string_view s) {
  int v = 0;
  const auto [q, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || q != s.data() + s.size()) return -1;
  return v;
}

/// Element time [us] to ns; nullopt when it does not fit (counted by the caller).
inline std::optional<TimeNs> us_to_ns(std::int64_t us) {
  if (us < 0 || us > kMaxUs) return std::nullopt;
  return us * 1000;
}

}  // namespace

const char* to_string(Compression c) {
  switch (c) {
    case Compression::kNone:
      return "none";
    case Compression::kLz4:
      return "lz4";
    case Compression::kLz4High:
      return "lz4-high";
    case Compression::kZstd:
      return "zstd";
    case Compression::kZstdHigh:
      return "zstd-high";
  }
  return "?";
}

std::vector<StreamInfo> parse_info_node(std::string_view xml) {
  // Stream nodes: <node name="ID" path=".../outInfo/ID/">; each stream's attributes lie between
  // its tag and the next stream node.
  struct Start {
    std::size_t at;
    std::string_view id;
  };
  std::vector<Start> starts;
  std::size_t p = 0;
  while ((p = xml.find("<node", p)) != std::string_view::npos) {
    const std::size_t close = xml.find('>', p);
    if (close == std::string_view::npos) break;
    const std::string_view tag = xml.substr(p, close - p);
    p = close + 1;
    const auto path = xml_attr(tag, "path");
    if (!path || path->size() < 2 || path->back() != '/') continue;
    const std::string_view inner = path->substr(0, path->size() - 1);
    const std::size_t slash = inner.rfind('/');
    if (slash == std::string_view::npos) continue;
    const std::string_view parent = inner.substr(0, slash);
    if (parent.size() < 7 || parent.substr(parent.size() - 7) != "outInfo") continue;
    starts.push_back({p, inner.substr(slash + 1)});
  }
  std::vector<StreamInfo> streams;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const std::size_t end = k + 1 < starts.size() ? starts[k + 1].at : xml.size();
    const std::string_view body = xml.substr(starts[k].at, end - starts[k].at);
    StreamInfo s;
    const auto [q, ec] =
        std::from_chars(starts[k].id.data(), starts[k].id.data() + starts[k].id.size(), s.id);
    if (ec != std::errc() || q != starts[k].id.data() + starts[k].id.size()) {
      throw InputError(
          fmt::format("AEDAT4 header: stream node '{}' has no integer id", starts[k].id));
    }
    const auto type = attr_value(body, "typeIdentifier");
    if (!type) {
      throw InputError(fmt::format("AEDAT4 header: stream {} has no typeIdentifier", s.id));
    }
    s.type = std::string(*type);
    s.name = std::string(attr_value(body, "originalOutputName").value_or(""));
    s.source = std::string(attr_value(body, "source").value_or(""));
    s.width = std::max(0, parse_int(attr_value(body, "sizeX").value_or("")));
    s.height = std::max(0, parse_int(attr_value(body, "sizeY").value_or("")));
    for (const StreamInfo& o : streams) {
      if (o.id == s.id) throw InputError(fmt::format("AEDAT4 header: stream id {} twice", s.id));
    }
    streams.push_back(std::move(s));
  }
  return streams;
}

void decode_packet(std::string_view type, std::span<const std::uint8_t> body, Packet& p) {
  p.events.clear();
  p.imu.clear();
  p.triggers = p.frames = p.negative_coords = p.bad_times = 0;
  p.has_time = false;
  auto stamp = [&p](TimeNs t) {
    if (!p.has_time) p.t_first_ns = t;
    p.t_last_ns = t;
    p.has_time = true;
  };
  if (type == "FRME") {
    p.frames = 1;
    return;
  }
  if (type != "EVTS" && type != "IMUS" && type != "TRIG") return;
  const FlatBuffer fb(size_prefixed(body, type), type == "EVTS"   ? "EventPacket"
                                                 : type == "IMUS" ? "IMUPacket"
                                                                  : "TriggerPacket");
  const FlatBuffer::Table root = fb.root();
  if (type == "EVTS") {
    // struct Event { int64 timestamp; int16 x; int16 y; bool polarity; } (16 bytes, aligned)
    const auto [first, n] = fb.vec(root, 0, 16);
    p.events.reserve(static_cast<std::size_t>(n));
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::uint64_t at = first + 16 * k;
      const auto t = us_to_ns(fb.load<std::int64_t>(at));
      const auto x = fb.load<std::int16_t>(at + 8), y = fb.load<std::int16_t>(at + 10);
      if (!t) {
        ++p.bad_times;
        continue;
      }
      if (x < 0 || y < 0) {
        ++p.negative_coords;
        continue;
      }
      p.events.push_back(Event{*t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y),
                               fb.load<std::uint8_t>(at + 12) != 0});
    }
    if (!p.events.empty()) {
      p.t_first_ns = p.events.front().t_ns;
      p.t_last_ns = p.events.back().t_ns;
      p.has_time = true;
    }
  } else if (type == "IMUS") {
    // table IMU { timestamp:int64; temperature:float; accelerometerX..Z:float [g];
    //             gyroscopeX..Z:float [deg/s]; magnetometerX..Z:float [uT] }
    const auto [first, n] = fb.vec(root, 0, 4);
    p.imu.reserve(static_cast<std::size_t>(n));
    for (std::uint64_t k = 0; k < n; ++k) {
      const FlatBuffer::Table e = fb.table_in_vector(first, k);
      const auto t = us_to_ns(fb.scalar<std::int64_t>(e, 0, 0));
      if (!t) {
        ++p.bad_times;
        continue;
      }
      ImuSample s;
      s.t_ns = *t;
      for (int a = 0; a < 3; ++a) {
        s.acc[a] = static_cast<double>(fb.scalar<float>(e, 2 + a, 0.0f)) * kStandardGravity;
        s.gyro[a] = static_cast<double>(fb.scalar<float>(e, 5 + a, 0.0f)) * kDegToRad;
      }
      p.imu.push_back(s);
      stamp(s.t_ns);
    }
  } else {
    // table Trigger { timestamp:int64; type:TriggerType (int8) }
    const auto [first, n] = fb.vec(root, 0, 4);
    for (std::uint64_t k = 0; k < n; ++k) {
      const FlatBuffer::Table e = fb.table_in_vector(first, k);
      const auto t = us_to_ns(fb.scalar<std::int64_t>(e, 0, 0));
      (void)fb.scalar<std::int8_t>(e, 1, 0);  // the type: checked to lie inside the table
      if (!t) {
        ++p.bad_times;
        continue;
      }
      ++p.triggers;
      stamp(*t);
    }
  }
}

// ---- Reader -------------------------------------------------------------------------------------
struct Reader::Codec {
#if AQUAEV_IO_LZ4
  LZ4F_dctx* lz4 = nullptr;
#endif
#if AQUAEV_IO_ZSTD
  ZSTD_DCtx* zstd = nullptr;
#endif
  ~Codec() {
#if AQUAEV_IO_LZ4
    if (lz4 != nullptr) LZ4F_freeDecompressionContext(lz4);
#endif
#if AQUAEV_IO_ZSTD
    if (zstd != nullptr) ZSTD_freeDCtx(zstd);
#endif
  }
};

Reader::Reader(const std::string& path) : path_(path), codec_(std::make_unique<Codec>()) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(fmt::format("{}: no such AEDAT4 file", path));
  file_bytes_ = std::filesystem::file_size(path, ec);
  f_.reset(std::fopen(path.c_str(), "rb"));
  if (!f_) throw InputError(fmt::format("{}: cannot open", path));
  char head[18];
  if (std::fread(head, 1, sizeof head, f_.get()) != sizeof head ||
      std::string_view(head, kMagic.size()) != kMagic) {
    throw InputError(fmt::format("{}: not an AEDAT 4.0 file (no '#!AER-DAT4.0' magic)", path));
  }
  std::int32_t n;
  std::memcpy(&n, head + kMagic.size(), 4);
  if (n <= 0 || static_cast<std::uint64_t>(n) > std::min(kMaxHeaderBytes, file_bytes_ - 18)) {
    throw InputError(
        fmt::format("{}: AEDAT4 header size {} is impossible for a {}-byte file (cut or corrupt)",
                    path, n, file_bytes_));
  }
  std::vector<std::uint8_t> hb(static_cast<std::size_t>(n));
  if (std::fread(hb.data(), 1, hb.size(), f_.get()) != hb.size())
    throw InputError(fmt::format("{}: cannot read the AEDAT4 header", path));
  pos_ = 18 + static_cast<std::uint64_t>(n);
  std::int64_t table_pos = -1;
  std::string_view xml;
  try {
    // table IOHeader { compression:CompressionType (int32); dataTablePosition:int64 = -1;
    //                  infoNode:string }
    const FlatBuffer fb(hb, "IOHeader");
    const FlatBuffer::Table root = fb.root();
    const auto c = fb.scalar<std::int32_t>(root, 0, 0);
    if (c < 0 || c > 4) throw InputError(fmt::format("unknown compression type {}", c));
    compression_ = static_cast<Compression>(c);
    table_pos = fb.scalar<std::int64_t>(root, 1, -1);
    xml = fb.str(root, 2);
    streams_ = parse_info_node(xml);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: AEDAT4 header: {}", path, e.what()));
  }
  if (streams_.empty())
    throw InputError(fmt::format("{}: the AEDAT4 header names no stream", path));
  selected_.assign(streams_.size(), true);
#if !AQUAEV_IO_LZ4
  if (compression_ == Compression::kLz4 || compression_ == Compression::kLz4High)
    throw InputError(fmt::format("{}: LZ4-compressed AEDAT4 needs AquaEV built with liblz4", path));
#endif
#if !AQUAEV_IO_ZSTD
  if (compression_ == Compression::kZstd || compression_ == Compression::kZstdHigh)
    throw InputError(
        fmt::format("{}: Zstandard-compressed AEDAT4 needs AquaEV built with libzstd", path));
#endif
  // Packets end at the data table when it lies inside the file, else at the end of the file
  // (a recording that was not closed).
  end_ = file_bytes_;
  if (table_pos >= static_cast<std::int64_t>(pos_) &&
      static_cast<std::uint64_t>(table_pos) < file_bytes_) {
    end_ = static_cast<std::uint64_t>(table_pos);
    read_table(table_pos);
  }
}

Reader::~Reader() = default;

void Reader::read_table(std::int64_t position) {
  // table FileDataTable { Table:[FileDataDefinition] }; table FileDataDefinition {
  //   ByteOffset:int64; PacketInfo:PacketHeader (struct int32 StreamID, int32 Size);
  //   NumElements:int64; TimestampStart:int64; TimestampEnd:int64 }
  // Compressed like the packets. A table that cannot be read is ignored (has_table() false):
  // the packets are the data.
  const std::uint64_t n = file_bytes_ - static_cast<std::uint64_t>(position);
  if (n > kMaxPacketBytes) return;
  try {
    raw_.resize(static_cast<std::size_t>(n));
    if (::fseeko(f_.get(), static_cast<off_t>(position), SEEK_SET) != 0 ||
        std::fread(raw_.data(), 1, raw_.size(), f_.get()) != raw_.size()) {
      return;
    }
    const auto body = decompress(raw_, static_cast<std::uint64_t>(position));
    const FlatBuffer fb(size_prefixed(body, "FTAB"), "FileDataTable");
    const FlatBuffer::Table root = fb.root();
    const auto [first, count] = fb.vec(root, 0, 4);
    std::vector<TableEntry> t;
    t.reserve(static_cast<std::size_t>(count));
    for (std::uint64_t k = 0; k < count; ++k) {
      const FlatBuffer::Table e = fb.table_in_vector(first, k);
      TableEntry te{};
      const auto info = fb.field(e, 1, 8);
      te.stream = info ? fb.load<std::int32_t>(*info) : -1;
      te.elements = fb.scalar<std::int64_t>(e, 2, 0);
      te.t_start = fb.scalar<std::int64_t>(e, 3, 0);
      te.t_end = fb.scalar<std::int64_t>(e, 4, 0);
      t.push_back(te);
    }
    table_ = std::move(t);
    table_ok_ = true;
  } catch (const InputError&) {
    table_.clear();
    table_ok_ = false;
  }
}

std::optional<std::pair<TimeNs, TimeNs>> Reader::table_span(std::int32_t id) const {
  std::optional<std::pair<TimeNs, TimeNs>> span;
  for (const TableEntry& e : table_) {
    if (e.stream != id) continue;
    const auto a = us_to_ns(e.t_start), b = us_to_ns(e.t_end);
    if (!a || !b) continue;
    if (!span) span = std::pair{*a, *b};
    span->first = std::min(span->first, *a);
    span->second = std::max(span->second, *b);
  }
  return span;
}

std::pair<std::uint64_t, std::uint64_t> Reader::table_counts(std::int32_t id) const {
  std::uint64_t packets = 0, elements = 0;
  for (const TableEntry& e : table_) {
    if (e.stream != id) continue;
    ++packets;
    if (e.elements > 0) elements += static_cast<std::uint64_t>(e.elements);
  }
  return {packets, elements};
}

void Reader::select(const std::vector<std::int32_t>& ids) {
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    selected_[i] = std::find(ids.begin(), ids.end(), streams_[i].id) != ids.end();
  }
}

const StreamInfo* Reader::find(std::int32_t id) const {
  for (const StreamInfo& s : streams_) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

std::span<const std::uint8_t> Reader::decompress(std::span<const std::uint8_t> src,
                                                 std::uint64_t at) {
  auto grow = [&](std::size_t produced) {
    if (produced < out_.size()) return;
    if (out_.size() >= kMaxPacketBytes) {
      throw InputError(fmt::format("the packet at byte {} decompresses to more than {} MiB", at,
                                   kMaxPacketBytes >> 20));
    }
    out_.resize(std::min(kMaxPacketBytes, std::max<std::size_t>(1 << 16, 2 * out_.size())));
  };
  switch (compression_) {
    case Compression::kNone:
      return src;
    case Compression::kLz4:
    case Compression::kLz4High: {
#if AQUAEV_IO_LZ4
      if (codec_->lz4 == nullptr &&
          LZ4F_isError(LZ4F_createDecompressionContext(&codec_->lz4, LZ4F_VERSION))) {
        throw InputError("cannot create an LZ4 decompression context");
      }
      LZ4F_resetDecompressionContext(codec_->lz4);
      std::size_t produced = 0, consumed = 0;
      for (;;) {
        grow(produced);
        std::size_t dst = out_.size() - produced, in = src.size() - consumed;
        const std::size_t r = LZ4F_decompress(codec_->lz4, out_.data() + produced, &dst,
                                              src.data() + consumed, &in, nullptr);
        if (LZ4F_isError(r)) {
          LZ4F_resetDecompressionContext(codec_->lz4);
          throw InputError(
              fmt::format("LZ4 error in the packet at byte {}: {}", at, LZ4F_getErrorName(r)));
        }
        produced += dst;
        consumed += in;
        if (r == 0 && consumed == src.size()) break;  // last frame complete
        if (r != 0 && dst == 0 && (in == 0 || consumed == src.size()) && produced < out_.size()) {
          LZ4F_resetDecompressionContext(codec_->lz4);
          throw InputError(fmt::format("the LZ4 data of the packet at byte {} is cut short", at));
        }
      }
      return {out_.data(), produced};
#else
      throw InputError("LZ4-compressed AEDAT4 needs AquaEV built with liblz4");
#endif
    }
    case Compression::kZstd:
    case Compression::kZstdHigh: {
#if AQUAEV_IO_ZSTD
      if (codec_->zstd == nullptr) codec_->zstd = ZSTD_createDCtx();
      if (codec_->zstd == nullptr) throw InputError("cannot create a Zstandard context");
      ZSTD_DCtx_reset(codec_->zstd, ZSTD_reset_session_only);
      ZSTD_inBuffer in{src.data(), src.size(), 0};
      std::size_t produced = 0;
      for (;;) {
        grow(produced);
        ZSTD_outBuffer out{out_.data(), out_.size(), produced};
        const std::size_t in_before = in.pos;
        const std::size_t r = ZSTD_decompressStream(codec_->zstd, &out, &in);
        if (ZSTD_isError(r)) {
          throw InputError(fmt::format("Zstandard error in the packet at byte {}: {}", at,
                                       ZSTD_getErrorName(r)));
        }
        const bool progress = out.pos > produced || in.pos > in_before;
        produced = out.pos;
        if (r == 0 && in.pos == in.size) break;  // frame complete, input used up
        if (!progress && produced < out_.size()) {
          throw InputError(
              fmt::format("the Zstandard data of the packet at byte {} is cut short", at));
        }
      }
      return {out_.data(), produced};
#else
      throw InputError("Zstandard-compressed AEDAT4 needs AquaEV built with libzstd");
#endif
    }
  }
  throw InputError("unknown compression");
}

bool Reader::next(Packet& p) {
  for (;;) {
    if (pos_ >= end_) return false;
    const std::uint64_t at = pos_;
    if (end_ - pos_ < 8) {
      if (end_ != file_bytes_) {
        throw InputError(fmt::format("{}: {} stray bytes at byte {} before the data table", path_,
                                     end_ - pos_, at));
      }
      truncated_bytes_ += end_ - pos_;
      pos_ = end_;
      return false;
    }
    std::uint8_t h[8];
    if (::fseeko(f_.get(), static_cast<off_t>(pos_), SEEK_SET) != 0 ||
        std::fread(h, 1, 8, f_.get()) != 8)
      throw InputError(fmt::format("{}: cannot read at byte {}", path_, at));
    std::int32_t id, size;
    std::memcpy(&id, h, 4);
    std::memcpy(&size, h + 4, 4);
    const StreamInfo* s = find(id);
    if (s == nullptr) {
      std::string known;
      for (const StreamInfo& k : streams_)
        known += fmt::format("{}{} {}", known.empty() ? "" : ", ", k.id, k.type);
      throw InputError(fmt::format(
          "{}: packet at byte {}: stream id {} is not in the header (streams: {}); the file is "
          "corrupt",
          path_, at, id, known));
    }
    if (size <= 0 || static_cast<std::uint64_t>(size) > kMaxPacketBytes) {
      throw InputError(fmt::format("{}: packet at byte {} (stream {} {}): impossible size {}",
                                   path_, at, id, s->type, size));
    }
    if (static_cast<std::uint64_t>(size) > end_ - pos_ - 8) {
      if (end_ == file_bytes_) {  // cut by the end of the file: counted, the stream ends here
        truncated_bytes_ += end_ - pos_;
        pos_ = end_;
        return false;
      }
      throw InputError(fmt::format(
          "{}: packet at byte {} (stream {} {}) of {} bytes runs past the data table at byte {}",
          path_, at, id, s->type, size, end_));
    }
    pos_ += 8 + static_cast<std::uint64_t>(size);
    const auto index = static_cast<std::size_t>(s - streams_.data());
    if (!selected_[index]) {
      ++skipped_packets_;
      continue;
    }
    p.stream_id = id;
    p.stream = s;
    p.offset = at;
    if (s->type == "FRME") {  // frames are not decoded (nor decompressed)
      decode_packet(s->type, {}, p);
      return true;
    }
    raw_.resize(static_cast<std::size_t>(size));
    if (std::fread(raw_.data(), 1, raw_.size(), f_.get()) != raw_.size())
      throw InputError(fmt::format("{}: cannot read the packet at byte {}", path_, at));
    try {
      decode_packet(s->type, decompress(raw_, at), p);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: packet at byte {} (stream {} {}): {}", path_, at, id,
                                   s->type, e.what()));
    }
    return true;
  }
}

}  // namespace aquaev::io::aedat4
