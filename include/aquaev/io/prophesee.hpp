#pragma once
/// \file Prophesee event encodings and the RAW file header, decoded by hand (no Metavision SDK):
/// EVT 2.0 (32-bit words), EVT 2.1 (64-bit vectorised words, both word orders) and EVT 3.0
/// (16-bit words with state). One EVT 3.0 decoder serves the ROS1 path (event_camera_msgs
/// `evt3` payloads, aquaev/io/ros_messages.hpp) and the RAW files (Metavision `.raw`).
/// Every decoder reads any bytes: a word it does not know is counted, never a crash; the state
/// (time high bits, rollovers, y, vector base) carries across calls, so a stream may be fed in
/// blocks of any size (a block that ends inside a word keeps the partial word for the next call).
/// Layouts follow the published format descriptions (docs.prophesee.ai, "EVT 2.0 / 2.1 / 3.0
/// Format"; the word-order variants of EVT 2.1 as OpenEB names them).

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "aquaev/core/types.hpp"

namespace aquaev::io {

/// Counters of one decoder (or a whole stream when summed).
struct DecodeCounts {
  std::uint64_t on = 0, off = 0;    ///< CD events kept
  std::uint64_t out_of_bounds = 0;  ///< CD events outside width x height (dropped)
  std::uint64_t triggers = 0;       ///< external-trigger words (not CD events)
  std::uint64_t before_time = 0;    ///< events before the first full time stamp (not emitted)
  std::uint64_t unknown_words = 0;  ///< words of an unknown code (skipped)
};

namespace prophesee {

/// The encodings of Prophesee event streams.
enum class Encoding {
  kEvt2,         ///< EVT 2.0: 32-bit words
  kEvt21,        ///< EVT 2.1, the whole 64-bit word little endian (valid mask in bits 0-31)
  kEvt21Legacy,  ///< EVT 2.1, IMX636 word order (OpenEB "endianness=legacy": halves swapped)
  kEvt3,         ///< EVT 3.0: 16-bit words
};
/// "evt2", "evt21", "evt21-legacy", "evt3".
const char* to_string(Encoding e);
/// Bytes per word: 4, 8, 8, 2.
std::size_t word_bytes(Encoding e);

/// Where decoded events go and which are dropped.
struct Sink {
  EventArray* out = nullptr;
  std::uint32_t width = 0, height = 0;  ///< 0 = unknown: nothing is dropped
  bool drop_out_of_bounds = true;
  DecodeCounts* counts = nullptr;
};

/// EVT 3.0. TIME_HIGH (0x8) and TIME_LOW (0x6) build a 24-bit microsecond time; a TIME_HIGH step
/// back by more than half its range is a rollover (+2^24 us). ADDR_Y (0x0), ADDR_X (0x2: one
/// event), VECT_BASE_X (0x3), VECT_12 (0x4) / VECT_8 (0x5) (valid masks from base x, which then
/// advances by 12 / 8), EXT_TRIGGER (0xA) counted, CONTINUED_4 / padding / OTHERS / CONTINUED_12
/// (0x7, 0x9, 0xE, 0xF) skipped, the rest counted as unknown. Events before the first TIME_HIGH
/// + TIME_LOW pair are counted (before_time), not emitted.
/// Time: t_ns = sensor time [us] * 1000 + offset. The offset is 0 unless an anchor is given: then
/// the first valid sensor time is mapped to the anchor (ROS: the stamp of the first packet).
class Evt3Decoder {
 public:
  /// Decodes whole 16-bit little-endian words of `bytes` (a trailing odd byte is ignored).
  void decode(std::span<const std::uint8_t> bytes, const Sink& sink,
              std::optional<TimeNs> anchor = std::nullopt);
  /// True once a full time stamp was seen.
  [[nodiscard]] bool has_time() const { return valid_; }
  /// The current time [ns] (valid when has_time()). Unsigned 64-bit arithmetic that wraps, as
  /// upstream's decoders compute it (an anchor near the range's end in damaged data must not be
  /// signed overflow).
  [[nodiscard]] TimeNs now_ns() const {
    return static_cast<TimeNs>((high_ | low_) * 1000 + static_cast<std::uint64_t>(offset_ns_));
  }
  /// The anchor minus the first valid sensor time [ns] (0 until it is set, or without an
  /// anchor), so sensor time = event time - this.
  [[nodiscard]] std::int64_t offset_ns() const { return offset_ns_; }

 private:
  bool valid_ = false;
  bool have_high_ = false;
  std::uint64_t high_ = 0;  // (rollovers << 24) | (time_high << 12)
  std::uint16_t low_ = 0;
  std::uint16_t y_ = 0;
  std::uint16_t base_x_ = 0;
  bool pol_ = false;
  bool offset_set_ = false;
  std::int64_t offset_ns_ = 0;
};

/// EVT 2.0 and EVT 2.1 (one class: the same time scheme). EVT_TIME_HIGH (0x8) carries time bits
/// 6-33 [us], each CD / trigger word the low 6 bits; a TIME_HIGH step back by more than half the
/// 34-bit range is a rollover. EVT 2.0: CD_OFF (0x0) / CD_ON (0x1) words `ts:6 x:11 y:11` at
/// bits 22 / 11 / 0. EVT 2.1: EVT_NEG / EVT_POS with `ts:6 x:11 y:11` in the upper 32 bits and a
/// 32-bit valid mask (bit i = an event at x + i) in the lower (legacy order: the two halves
/// swapped). EXT_TRIGGER (0xA) counted; OTHERS (0xE) and CONTINUED (0xF) skipped; other codes
/// counted as unknown; events before the first TIME_HIGH counted (before_time).
/// t_ns = sensor time [us] * 1000.
class Evt2Decoder {
 public:
  explicit Evt2Decoder(Encoding e);
  /// Decodes the whole words of `bytes`; a partial word at the end is kept for the next call.
  void decode(std::span<const std::uint8_t> bytes, const Sink& sink);
  /// Bytes of a word cut by the end of the last call, held for the next one.
  [[nodiscard]] std::size_t pending_bytes() const { return partial_n_; }

 private:
  template <int kWordBytes, bool kLegacy>
  void run(const std::uint8_t* p, std::size_t words, const Sink& sink);
  void set_high(std::uint64_t high28);

  Encoding enc_;
  bool have_high_ = false;
  std::uint64_t base_ = 0;  // (rollovers << 34) | (time_high << 6)
  std::uint8_t partial_[8] = {};
  std::size_t partial_n_ = 0;
};

/// Any of the three, chosen at run time (what a RAW file reader holds).
class StreamDecoder {
 public:
  explicit StreamDecoder(Encoding e) : enc_(e), evt2_(e) {}
  /// Decodes `bytes`; a word cut by the end of `bytes` is completed by the next call.
  void decode(std::span<const std::uint8_t> bytes, const Sink& sink);
  [[nodiscard]] Encoding encoding() const { return enc_; }
  /// Bytes of an incomplete last word held back (a cut file loses them).
  [[nodiscard]] std::size_t pending_bytes() const {
    return enc_ == Encoding::kEvt3 ? (evt3_pending_ ? 1 : 0) : evt2_.pending_bytes();
  }

 private:
  Encoding enc_;
  Evt3Decoder evt3_;
  Evt2Decoder evt2_;
  std::uint8_t evt3_byte_ = 0;
  bool evt3_pending_ = false;
};

/// A RAW file's `% key value` header (docs.prophesee.ai, "RAW File Format").
struct RawHeader {
  std::map<std::string, std::string> keys;  ///< every `% key value` line (last one wins)
  std::size_t data_offset = 0;              ///< first byte of event data
  std::optional<Encoding> encoding;         ///< from `format` (EVT2, EVT21, EVT3) or `evt`
  int width = 0, height = 0;                ///< 0 = unknown
  std::string geometry_source;     ///< "format", "geometry", "width/height", "plugin_name <p>"
  bool evt21_order_stated = true;  ///< false: `evt 2.1` without a format line
};

/// Parses the header at the start of `head` (the first bytes of the file; the header must end
/// inside them). Lines `% key value` up to `% end` or the first line that does not start with
/// "% ". Encoding: `format EVT3;height=..;width=..` (EVT21 with `endianness=legacy` is the
/// IMX636 word order, without it the whole-word order), else `evt 2.0 | 2.1 | 3.0` (2.1 without a
/// format states no word order: evt21_order_stated is false and the reader finds it from the
/// data, see guess_evt21_order). Geometry: the format's width/height, else `geometry WxH`, else
/// `width`/`height`, else the plugin name (sensor_geometry_of_plugin). Throws InputError when the
/// header does not end inside `head`, a size is malformed, or the encoding is not one of these
/// (e.g. HISTO3D frames).
RawHeader parse_raw_header(std::string_view head);

/// The EVT 2.1 word order of `data` (the first words of a stream) when the header does not state
/// it: the order under which more of the first 4096 words carry a known type code (0x0, 0x1,
/// 0x8, 0xA, 0xE, 0xF); under the wrong order the type nibble is made of valid-mask bits. Ties
/// give kEvt21Legacy (the IMX636 order).
Encoding guess_evt21_order(std::span<const std::uint8_t> data);

/// The sensor size a HAL plugin name implies (Gen3.1 VGA 640x480, Gen4 / Gen4.1 / IMX636 /
/// IMX646 HD 1280x720, GenX320 320x320); nullopt for names not in that list.
std::optional<std::pair<int, int>> sensor_geometry_of_plugin(std::string_view plugin_name);

}  // namespace prophesee
}  // namespace aquaev::io
