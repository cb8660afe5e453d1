/// libFuzzer target for the CDR (ROS2) message decoders (aquaev/io/cdr.hpp) and rosbag2 message
/// blobs: every input must decode or throw InputError (std::runtime_error for a bad zstd blob);
/// never crash, hang or read out of bounds. The first byte picks the decoder; the rest is the
/// message. 6 is a per-message zstd blob (rosbag2 compression_mode MESSAGE): inflated as the
/// reader does, then parsed as an EventPacket. EventPackets are decoded with their encoding, twice
/// (the evt3 state carries over). Without libFuzzer: a corpus runner (corpus_main.hpp).

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "aquaev/core/error.hpp"
#include "aquaev/io/cdr.hpp"

#include "../src/io/decompress.hpp"

using namespace aquaev;
using namespace aquaev::io;

namespace {
void decode_packet(std::span<const std::uint8_t> msg) {
  const rosmsg::EventPacket p = cdr::parse_event_packet(msg);
  rosmsg::PacketDecoder d;
  EventArray out;
  d.decode(p, out);
  d.decode(p, out, false);
  const rosmsg::DecodeCounts& c = d.counts();
  if (c.on + c.off > 2 * p.events.size() * 12) __builtin_trap();  // at most 12 events per word
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::span<const std::uint8_t> msg(data + 1, size - 1);
  try {
    EventArray out;
    switch (data[0] % 7) {
      case 0:
        cdr::decode_event_array(msg, out);
        if (out.size() * 13 > msg.size()) __builtin_trap();  // no event from nothing
        break;
      case 1:
        decode_packet(msg);
        break;
      case 2:
        (void)cdr::decode_imu(msg);
        break;
      case 3:
        (void)cdr::decode_pose_stamped(msg);
        break;
      case 4:
        (void)cdr::decode_transform_stamped(msg);
        break;
      case 5:
        (void)cdr::decode_odometry(msg);
        break;
      default: {
        detail::Bytes inflated;
        try {
          detail::inflate_zstd(msg, inflated);
        } catch (const std::runtime_error&) {
          break;
        }
        decode_packet(inflated);
        break;
      }
    }
  } catch (const InputError&) {
  }
  return 0;
}

#include "corpus_main.hpp"
