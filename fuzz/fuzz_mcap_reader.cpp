/// libFuzzer target for the MCAP reader (aquaev/io/mcap_reader.hpp): any file must open and play
/// back or throw InputError; never crash, hang or read out of bounds. Covers the summary path,
/// the linear scan (no footer, damaged summary), resynchronisation after garbage, chunk
/// decompression (lz4, zstd), CRCs and cut-off chunks. Every message is also parsed as a CDR
/// EventPacket and decoded (the bytes rosbag2 hands on). The input is written to one temporary
/// file (the reader works on files). Without libFuzzer: a corpus runner (corpus_main.hpp).

#include <cstddef>
#include <cstdint>

#include "aquaev/core/error.hpp"
#include "aquaev/io/cdr.hpp"
#include "aquaev/io/mcap_reader.hpp"

#include "scratch_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = aquaev::fuzz::write_scratch(data, size, ".mcap");
  try {
    aquaev::io::McapReader reader(path);
    aquaev::io::McapMessage m;
    aquaev::EventArray out;
    while (reader.next(m)) {
      try {
        const auto p = aquaev::io::cdr::parse_event_packet(m.data);
        aquaev::io::rosmsg::PacketDecoder d;
        out.clear();
        d.decode(p, out);
      } catch (const aquaev::InputError&) {
      }
    }
    (void)reader.recovery();
  } catch (const aquaev::InputError&) {
  }
  return 0;
}

#include "corpus_main.hpp"
