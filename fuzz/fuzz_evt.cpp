/// libFuzzer target for the Prophesee decoders (aquaev/io/prophesee.hpp): EVT 2.0, EVT 2.1 (both
/// word orders) and EVT 3.0 words, and the RAW `%` header. Byte 0 picks the decoder, byte 1 where
/// the rest is cut in two calls (so a word split across calls and the carried state are
/// exercised); decoding must never crash, hang or read out of bounds, and never emit more
/// events than the words can hold. Byte 0 = 4: the rest is a RAW header (InputError allowed).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "aquaev/core/error.hpp"
#include "aquaev/io/prophesee.hpp"

using namespace aquaev;
using namespace aquaev::io;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::span<const std::uint8_t> rest(data + 2, size - 2);
  const int mode = data[0] % 5;
  if (mode == 4) {
    try {
      (void)prophesee::parse_raw_header(
          std::string_view(reinterpret_cast<const char*>(rest.data()), rest.size()));
    } catch (const InputError&) {
    }
    return 0;
  }
  static constexpr prophesee::Encoding kEnc[] = {
      prophesee::Encoding::kEvt2, prophesee::Encoding::kEvt21, prophesee::Encoding::kEvt21Legacy,
      prophesee::Encoding::kEvt3};
  const prophesee::Encoding enc = kEnc[mode];
  EventArray out;
  DecodeCounts c;
  const bool drop = (data[1] & 1) != 0;
  const prophesee::Sink sink{&out, drop ? 640u : 0u, drop ? 480u : 0u, drop, &c};
  prophesee::StreamDecoder d(enc);
  const std::size_t cut = rest.empty() ? 0 : data[1] % (rest.size() + 1);
  d.decode(rest.subspan(0, cut), sink);
  d.decode(rest.subspan(cut), sink);
  // at most 32 events per 8-byte EVT 2.1 word, 12 per 2-byte EVT 3.0 word
  if (c.on + c.off > 6 * rest.size() || out.size() != c.on + c.off) __builtin_trap();
  for (const Event& e : out) {
    if (drop && (e.x >= 640 || e.y >= 480)) __builtin_trap();
  }
  if (enc == prophesee::Encoding::kEvt21 || enc == prophesee::Encoding::kEvt21Legacy)
    (void)prophesee::guess_evt21_order(rest);
  return 0;
}

#include "corpus_main.hpp"
