#pragma once
/// \file Internal: chunk decompression shared by the ROS1 bag and MCAP readers (bz2, the LZ4 frame
/// format, zstd frames) and the CRC32 that MCAP uses. Each codec is optional at build time
/// (AQUAEV_IO_BZ2 / AQUAEV_IO_LZ4 / AQUAEV_IO_ZSTD); without it decompressing that codec throws
/// and says which library AquaEV was built without.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "bytes.hpp"

namespace aquaev::io::detail {

/// Decompresses `src` (codec "bz2", "lz4" or "zstd") into `dst`, whose stated uncompressed size
/// is `size`. `dst` grows with the output (to at most `size`: a damaged size field costs nothing
/// until data is decoded); returns the bytes produced (dst may be larger). With `partial` (the
/// data was cut off), a stream that ends early is not an error: the bytes decoded so far are
/// returned. Otherwise a short or long result, a corrupt stream or an unknown codec throws
/// std::runtime_error naming the codec.
std::size_t decompress(std::string_view codec, std::span<const std::uint8_t> src, Bytes& dst,
                       std::size_t size, bool partial = false);

/// Compresses `src` with codec "lz4" (frame format) or "zstd" into `out` (replacing it); writers
/// of test and benchmark data. Throws std::runtime_error for an unknown or absent codec.
void compress(std::string_view codec, std::span<const std::uint8_t> src,
              std::vector<std::uint8_t>& out);

/// The decompressed size a zstd frame states in its header, or nullopt (not stated, not a zstd
/// frame, or built without libzstd).
std::optional<std::uint64_t> zstd_frame_size(std::span<const std::uint8_t> src);

/// Decompresses one zstd frame that states its size (rosbag2's per-message compression) into
/// `out`; throws std::runtime_error when the size is missing, above max(16 MiB, 256 x the frame's
/// size) or 1 GiB, or the frame is bad.
void inflate_zstd(std::span<const std::uint8_t> src, Bytes& out);

/// True when this build can decompress `codec` ("" / "none" always).
bool codec_available(std::string_view codec);

/// CRC-32 (IEEE 802.3, reflected, as zlib and MCAP compute it) of `data`, continuing from `crc`.
std::uint32_t crc32(std::span<const std::uint8_t> data, std::uint32_t crc = 0);

}  // namespace aquaev::io::detail
