/// libFuzzer target for the AEDAT 4.0 reader (aquaev/io/aedat4.hpp). Byte 0 picks the part:
/// 0: the rest is a whole file (written to a temporary file; header, XML, packets, LZ4 / Zstd,
/// data table), read to its end; 1-3: the rest is a decompressed EVTS / IMUS / TRIG packet body
/// (the bounds-checked FlatBuffer reader); 4: the rest is an infoNode XML. Every input must
/// decode or throw InputError; never crash, hang, read out of bounds or allocate without bound.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "aquaev/core/error.hpp"
#include "aquaev/io/aedat4.hpp"

#include "scratch_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  using namespace aquaev::io;
  try {
    switch (data[0] % 5) {
      case 0: {
        aedat4::Reader r(aquaev::fuzz::write_scratch(rest.data(), rest.size()));
        (void)r.table_span(0);
        aedat4::Packet p;
        while (r.next(p)) {
        }
        break;
      }
      case 1:
      case 2:
      case 3: {
        static const char* const kType[] = {"EVTS", "IMUS", "TRIG"};
        aedat4::Packet p;
        aedat4::decode_packet(kType[data[0] % 5 - 1], rest, p);
        if (p.events.size() > rest.size() / 16 || p.imu.size() > rest.size() / 4) __builtin_trap();
        break;
      }
      default:
        (void)aedat4::parse_info_node(
            std::string_view(reinterpret_cast<const char*>(rest.data()), rest.size()));
    }
  } catch (const aquaev::InputError&) {
  }
  return 0;
}

#include "corpus_main.hpp"
