/// Chunk decompression (src/io/decompress.hpp): exact sizes, a size field that lies either way is
/// an error, a huge stated size costs memory only as data is decoded, a cut stream decodes to a
/// prefix when asked; CRC-32 against known values.

#include <random>
#include <string>

#include <gtest/gtest.h>

#include "../../../src/io/decompress.hpp"

namespace aquaev::io::detail {
namespace {

std::vector<std::uint8_t> sample(std::size_t n) {
  std::vector<std::uint8_t> v(n);
  std::mt19937 rng(2);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = static_cast<std::uint8_t>(i % 251 < 200 ? i % 7 : rng());
  return v;
}

TEST(Decompress, ExactSizeLyingSizeHugeSizeAndCutStreams) {
  const auto data = sample(3 << 20);
  for (const char* codec : {"lz4", "zstd"}) {
    if (!codec_available(codec)) continue;
    std::vector<std::uint8_t> packed;
    compress(codec, data, packed);
    Bytes out;
    ASSERT_EQ(decompress(codec, packed, out, data.size()), data.size()) << codec;
    EXPECT_TRUE(std::equal(data.begin(), data.end(), out.begin())) << codec;
    // The stated size is one byte too large, one too small.
    EXPECT_THROW(decompress(codec, packed, out, data.size() + 1), std::runtime_error) << codec;
    EXPECT_THROW(decompress(codec, packed, out, data.size() - 1), std::runtime_error) << codec;
    // 1 GiB stated for 3 MB of data: an error, and the buffer grew with the data only.
    Bytes big;
    EXPECT_THROW(decompress(codec, packed, big, std::size_t{1} << 30), std::runtime_error);
    EXPECT_LE(big.size(), std::size_t{8} << 20) << codec;
    // Cut in the middle: an error, or with `partial` a prefix of the data.
    const std::span<const std::uint8_t> half(packed.data(), packed.size() / 2);
    EXPECT_THROW(decompress(codec, half, out, data.size()), std::runtime_error) << codec;
    const std::size_t n = decompress(codec, half, out, data.size(), /*partial=*/true);
    EXPECT_GT(n, 0u) << codec;
    EXPECT_LT(n, data.size()) << codec;
    EXPECT_TRUE(
        std::equal(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(n), out.begin()))
        << codec;
  }
  EXPECT_THROW(
      {
        Bytes out;
        decompress("xz", data, out, data.size());
      },
      std::runtime_error);
}

TEST(Decompress, Crc32KnownValues) {
  const std::string s = "123456789";  // the standard check value of CRC-32/ISO-HDLC
  EXPECT_EQ(crc32({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
  // incremental = whole
  const auto d = sample(10'000);
  const std::uint32_t whole = crc32(d);
  const std::uint32_t part = crc32(std::span(d).subspan(3'333), crc32(std::span(d).first(3'333)));
  EXPECT_EQ(part, whole);
}

}  // namespace
}  // namespace aquaev::io::detail
