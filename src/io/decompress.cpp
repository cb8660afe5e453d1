/// Chunk decompression for the bag and MCAP readers, each codec through its Debian library.

#include "decompress.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#if AQUAEV_IO_BZ2
#include <bzlib.h>
#endif
#if AQUAEV_IO_LZ4
#include <lz4frame.h>
#endif
#if AQUAEV_IO_ZSTD
#include <zstd.h>
#endif

#ifndef AQUAEV_IO_BZ2
#define AQUAEV_IO_BZ2 0
#endif
#ifndef AQUAEV_IO_LZ4
#define AQUAEV_IO_LZ4 0
#endif
#ifndef AQUAEV_IO_ZSTD
#define AQUAEV_IO_ZSTD 0
#endif

namespace aquaev::io::detail {

namespace {

[[noreturn, maybe_unused]] void not_built(std::string_view codec, const char* library) {
  throw std::runtime_error(fmt::format(
      "{}-compressed data, but AquaEV was built without {} (install it: scripts/install-deps.sh)",
      codec, library));
}

[[maybe_unused]] std::size_t finish(std::string_view codec, std::size_t got, std::size_t want,
                                    bool partial) {
  if (got != want && !(partial && got < want)) {
    throw std::runtime_error(
        fmt::format("{} data decompresses to {} bytes, not the stated {}", codec, got, want));
  }
  return got;
}

/// Output space that grows with what a decoder produces, up to the stated size: a damaged size
/// field costs nothing until data is actually decoded.
class Sink {
 public:
  Sink(Bytes& dst, std::size_t size) : dst_(dst), size_(size) {
    dst_.resize(std::min(size, kStart));
  }
  /// Makes room after `used` bytes; false when the buffer is full at the stated size.
  bool room(std::size_t used) {
    if (used < dst_.size()) return true;
    if (dst_.size() >= size_) return false;
    dst_.resize(std::min(size_, std::max(2 * dst_.size(), kStart)));
    return true;
  }
  std::uint8_t* at(std::size_t used) { return dst_.data() + used; }
  [[nodiscard]] std::size_t free(std::size_t used) const { return dst_.size() - used; }

 private:
  static constexpr std::size_t kStart = 256 << 10;
  Bytes& dst_;
  std::size_t size_;
};

#if AQUAEV_IO_BZ2
std::size_t bz2(std::span<const std::uint8_t> src, Bytes& dst, std::size_t size, bool partial) {
  bz_stream s{};
  if (BZ2_bzDecompressInit(&s, 0, 0) != BZ_OK) throw std::runtime_error("cannot start bz2");
  // bzlib's interface is not const-correct; it never writes through next_in.
  s.next_in = const_cast<char*>(reinterpret_cast<const char*>(src.data()));
  s.avail_in = static_cast<unsigned>(std::min<std::size_t>(src.size(), 0xFFFFFFFFu));
  Sink sink(dst, size);
  std::size_t used = 0;
  int rc = BZ_OK;
  bool larger = false;
  for (;;) {
    if (!sink.room(used)) {  // full at the stated size: the stream must end here
      char extra = 0;
      s.next_out = &extra;
      s.avail_out = 1;
      rc = BZ2_bzDecompress(&s);
      larger = s.avail_out == 0;
      break;
    }
    const auto n = static_cast<unsigned>(std::min<std::size_t>(sink.free(used), 0xFFFFFFFFu));
    s.next_out = reinterpret_cast<char*>(sink.at(used));
    s.avail_out = n;
    rc = BZ2_bzDecompress(&s);
    used += n - s.avail_out;
    if (rc != BZ_OK || (s.avail_in == 0 && s.avail_out > 0)) break;
  }
  BZ2_bzDecompressEnd(&s);
  if (larger) throw std::runtime_error("bz2 data decompresses to more than the stated size");
  if (rc == BZ_STREAM_END) return finish("bz2", used, size, partial);
  if (rc == BZ_OK && partial) return used;  // the input ended inside the stream
  throw std::runtime_error(fmt::format("bz2 data does not decompress (code {})", rc));
}
#endif

#if AQUAEV_IO_LZ4
std::size_t lz4(std::span<const std::uint8_t> src, Bytes& dst, std::size_t size, bool partial) {
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)))
    throw std::runtime_error("cannot create an LZ4 context");
  Sink sink(dst, size);
  std::size_t in = 0, out = 0, hint = 1;
  const char* error = nullptr;
  while (hint != 0) {
    // Full at the stated size: the frame may still end (checksum, end mark), with no output.
    const bool full = !sink.room(out);
    std::uint8_t extra = 0;
    std::size_t dst_n = full ? 1 : sink.free(out), src_n = src.size() - in;
    hint = LZ4F_decompress(ctx, full ? &extra : sink.at(out), &dst_n, src.data() + in, &src_n,
                           nullptr);
    if (LZ4F_isError(hint)) {
      error = LZ4F_getErrorName(hint);
      break;
    }
    if (full && dst_n > 0) {
      error = "output larger than stated";
      break;
    }
    in += src_n;
    out += dst_n;
    if (hint != 0 && dst_n == 0 && src_n == 0) {
      error = in == src.size() ? "data cut off" : "output larger than stated";
      break;
    }
  }
  LZ4F_freeDecompressionContext(ctx);
  if (error != nullptr && !(partial && in == src.size()))
    throw std::runtime_error(fmt::format("lz4 data does not decompress ({})", error));
  if (error != nullptr) return out;
  return finish("lz4", out, size, partial);
}
#endif

#if AQUAEV_IO_ZSTD
std::size_t zstd(std::span<const std::uint8_t> src, Bytes& dst, std::size_t size, bool partial) {
  ZSTD_DStream* ds = ZSTD_createDStream();
  if (ds == nullptr) throw std::runtime_error("cannot create a zstd stream");
  Sink sink(dst, size);
  ZSTD_inBuffer in{src.data(), src.size(), 0};
  std::size_t used = 0, rc = 1;
  bool larger = false;
  while (in.pos < in.size) {
    if (!sink.room(used)) {  // full at the stated size: no more output may follow
      std::uint8_t extra = 0;
      ZSTD_outBuffer one{&extra, 1, 0};
      rc = ZSTD_decompressStream(ds, &one, &in);
      larger = !ZSTD_isError(rc) && one.pos > 0;
      if (ZSTD_isError(rc) || larger || rc == 0) break;
      continue;
    }
    ZSTD_outBuffer out{sink.at(0), used + sink.free(used), used};
    rc = ZSTD_decompressStream(ds, &out, &in);
    used = out.pos;
    if (ZSTD_isError(rc)) break;
    if (rc != 0 && in.pos == in.size && out.pos < out.size) break;  // the input ended
  }
  ZSTD_freeDStream(ds);
  if (ZSTD_isError(rc))
    throw std::runtime_error(
        fmt::format("zstd data does not decompress ({})", ZSTD_getErrorName(rc)));
  if (larger) throw std::runtime_error("zstd data decompresses to more than the stated size");
  if (rc != 0 && !partial) throw std::runtime_error("zstd data cut off");
  return rc != 0 ? used : finish("zstd", used, size, partial);
}
#endif

/// CRC-32 lookup tables for slicing by 8 bytes (computed at compile time).
constexpr std::array<std::array<std::uint32_t, 256>, 8> make_crc_tables() {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][i] = c;
  }
  for (std::size_t s = 1; s < 8; ++s) {
    for (std::size_t i = 0; i < 256; ++i) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
  }
  return t;
}
constexpr auto kCrc = make_crc_tables();

}  // namespace

void compress(std::string_view codec, [[maybe_unused]] std::span<const std::uint8_t> src,
              [[maybe_unused]] std::vector<std::uint8_t>& out) {
  if (codec == "lz4") {
#if AQUAEV_IO_LZ4
    out.resize(LZ4F_compressFrameBound(src.size(), nullptr));
    const std::size_t n =
        LZ4F_compressFrame(out.data(), out.size(), src.data(), src.size(), nullptr);
    if (LZ4F_isError(n)) throw std::runtime_error("lz4 compression failed");
    out.resize(n);
    return;
#else
    not_built(codec, "liblz4");
#endif
  }
  if (codec == "zstd") {
#if AQUAEV_IO_ZSTD
    out.resize(ZSTD_compressBound(src.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), src.data(), src.size(), 1);
    if (ZSTD_isError(n)) throw std::runtime_error("zstd compression failed");
    out.resize(n);
    return;
#else
    not_built(codec, "libzstd");
#endif
  }
  throw std::runtime_error(fmt::format("unknown compression '{}'", codec));
}

std::optional<std::uint64_t> zstd_frame_size([[maybe_unused]] std::span<const std::uint8_t> src) {
#if AQUAEV_IO_ZSTD
  const unsigned long long n = ZSTD_getFrameContentSize(src.data(), src.size());
  if (n == ZSTD_CONTENTSIZE_UNKNOWN || n == ZSTD_CONTENTSIZE_ERROR) return std::nullopt;
  return n;
#else
  return std::nullopt;
#endif
}

void inflate_zstd(std::span<const std::uint8_t> src, Bytes& out) {
  // A message-sized frame that states more than 256 times its own size (and more than 16 MiB)
  // is a decompression bomb or damage, not a recorded message.
  const auto size = zstd_frame_size(src);
  const std::uint64_t bound =
      std::min<std::uint64_t>(1ull << 30, std::max<std::uint64_t>(16ull << 20, 256 * src.size()));
  if (!size) throw std::runtime_error("the zstd frame does not state its decompressed size");
  if (*size > bound)
    throw std::runtime_error(fmt::format(
        "the zstd frame of {} bytes states {} decompressed bytes (more than {}): implausible",
        src.size(), *size, bound));
  out.resize(decompress("zstd", src, out, static_cast<std::size_t>(*size)));
}

bool codec_available(std::string_view codec) {
  if (codec.empty() || codec == "none") return true;
  if (codec == "bz2") return AQUAEV_IO_BZ2 != 0;
  if (codec == "lz4") return AQUAEV_IO_LZ4 != 0;
  if (codec == "zstd") return AQUAEV_IO_ZSTD != 0;
  return false;
}

std::size_t decompress(std::string_view codec, std::span<const std::uint8_t> src,
                       [[maybe_unused]] Bytes& dst, [[maybe_unused]] std::size_t size,
                       [[maybe_unused]] bool partial) {
  if (codec == "bz2") {
#if AQUAEV_IO_BZ2
    return bz2(src, dst, size, partial);
#else
    not_built(codec, "libbz2");
#endif
  }
  if (codec == "lz4") {
#if AQUAEV_IO_LZ4
    return lz4(src, dst, size, partial);
#else
    not_built(codec, "liblz4");
#endif
  }
  if (codec == "zstd") {
#if AQUAEV_IO_ZSTD
    return zstd(src, dst, size, partial);
#else
    not_built(codec, "libzstd");
#endif
  }
  throw std::runtime_error(fmt::format("unknown compression '{}'", codec));
}

std::uint32_t crc32(std::span<const std::uint8_t> data, std::uint32_t crc) {
  std::uint32_t c = ~crc;
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  while (n >= 8) {
    const std::uint32_t lo = c ^ (std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 |
                                  std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24);
    c = kCrc[7][lo & 0xFF] ^ kCrc[6][(lo >> 8) & 0xFF] ^ kCrc[5][(lo >> 16) & 0xFF] ^
        kCrc[4][lo >> 24] ^ kCrc[3][p[4]] ^ kCrc[2][p[5]] ^ kCrc[1][p[6]] ^ kCrc[0][p[7]];
    p += 8;
    n -= 8;
  }
  while (n-- > 0) c = kCrc[0][(c ^ *p++) & 0xFF] ^ (c >> 8);
  return ~c;
}

}  // namespace aquaev::io::detail
