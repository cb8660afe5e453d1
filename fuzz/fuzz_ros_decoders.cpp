/// libFuzzer target for the hand-written binary decoders (aquaev/io/ros_messages.hpp): every
/// input must decode or throw InputError; never crash, hang or read out of bounds.
/// The first byte picks the decoder; the rest is the message (or, for 4..7, an EventPacket payload
/// in evt3 / mono / libcaer / libcaer_cmp, decoded twice to exercise the carried evt3 state).
/// Without clang's libFuzzer the same function is driven by a main() over files (regression runs).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <span>
#include <vector>

#include "aquaev/core/error.hpp"
#include "aquaev/io/ros_messages.hpp"

using namespace aquaev;
using namespace aquaev::io::rosmsg;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::span<const std::uint8_t> msg(data + 1, size - 1);
  try {
    EventArray out;
    switch (data[0] % 10) {
      case 0:
        decode_event_array(msg, out);
        break;
      case 1: {
        const EventPacket p = parse_event_packet(msg);
        PacketDecoder d;
        d.decode(p, out);
        break;
      }
      case 2:
        (void)decode_imu(msg);
        break;
      case 3:
        (void)decode_pose_stamped(msg);
        break;
      case 4:
      case 5:
      case 6:
      case 7: {
        static const char* const kEnc[] = {"evt3", "mono", "libcaer", "libcaer_cmp"};
        EventPacket p;
        p.header.stamp_ns = 1'600'000'000'000'000'000;
        p.width = 640;
        p.height = 480;
        p.encoding = kEnc[data[0] % 10 - 4];
        p.events = msg;
        PacketDecoder d;
        d.decode(p, out);
        d.decode(p, out, false);
        const DecodeCounts& c = d.counts();
        if (c.on + c.off > 2 * msg.size() * 12) __builtin_trap();  // at most 12 events per word
        break;
      }
      case 8:
        (void)decode_transform_stamped(msg);
        break;
      default:
        (void)decode_odometry(msg);
        break;
    }
  } catch (const InputError&) {
  }
  return 0;
}

#include "corpus_main.hpp"
