#pragma once
/// \file Internal: little-endian loads from unaligned bytes (the binary decoders read in place;
/// they static_assert a little-endian host).

#include <cstdint>
#include <cstring>

namespace aquaev::io::detail {

inline std::uint16_t ld16(const std::uint8_t* p) {
  std::uint16_t v;
  std::memcpy(&v, p, 2);
  return v;
}
inline std::uint32_t ld32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
inline std::uint64_t ld64(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

}  // namespace aquaev::io::detail
