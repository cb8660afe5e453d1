/// Prophesee EVT 2.0 / 2.1 / 3.0 decoders and the RAW header (see aquaev/io/prophesee.hpp).

#include "aquaev/io/prophesee.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"

#include "le_bytes.hpp"

namespace aquaev::io::prophesee {

static_assert(std::endian::native == std::endian::little,
              "the EVT decoders read little-endian words in place");

namespace {

using detail::ld16;
using detail::ld32;
using detail::ld64;

/// Emits one CD event (or counts it as out of bounds).
inline void emit(const Sink& s, TimeNs t, std::uint32_t x, std::uint32_t y, bool pol) {
  if (s.drop_out_of_bounds && s.width > 0 && s.height > 0 && (x >= s.width || y >= s.height)) {
    ++s.counts->out_of_bounds;
    return;
  }
  s.out->push_back(Event{t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), pol});
  ++(pol ? s.counts->on : s.counts->off);
}

constexpr std::uint64_t kHigh28Half = std::uint64_t{1} << 27;  // half the EVT 2.x TIME_HIGH range

}  // namespace

const char* to_string(Encoding e) {
  switch (e) {
    case Encoding::kEvt2:
      return "evt2";
    case Encoding::kEvt21:
      return "evt21";
    case Encoding::kEvt21Legacy:
      return "evt21-legacy";
    case Encoding::kEvt3:
      return "evt3";
  }
  return "?";
}

std::size_t word_bytes(Encoding e) {
  switch (e) {
    case Encoding::kEvt2:
      return 4;
    case Encoding::kEvt21:
    case Encoding::kEvt21Legacy:
      return 8;
    case Encoding::kEvt3:
      return 2;
  }
  return 1;
}

// ---- EVT 3.0 ------------------------------------------------------------------------------------
void Evt3Decoder::decode(std::span<const std::uint8_t> bytes, const Sink& sink,
                         std::optional<TimeNs> anchor) {
  const std::size_t n = bytes.size() / 2;
  const std::uint8_t* w8 = bytes.data();
  DecodeCounts& c = *sink.counts;
  sink.out->reserve(sink.out->size() + n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t w = ld16(w8 + 2 * i);
    switch (w >> 12) {
      case 0x0:  // ADDR_Y: y (11 bits), system type
        y_ = w & 0x7FF;
        break;
      case 0x2:  // ADDR_X: x (11 bits), polarity: one event at (x, y)
        if (!valid_) {
          ++c.before_time;
          break;
        }
        pol_ = ((w >> 11) & 1) != 0;
        emit(sink, now_ns(), w & 0x7FFu, y_, pol_);
        break;
      case 0x3:  // VECT_BASE_X: base x, polarity of the following vectors
        base_x_ = w & 0x7FF;
        pol_ = ((w >> 11) & 1) != 0;
        break;
      case 0x4:    // VECT_12: 12 valid bits from base x
      case 0x5: {  // VECT_8: 8 valid bits from base x
        const int bits = (w >> 12) == 0x4 ? 12 : 8;
        const unsigned mask = w & ((1u << bits) - 1u);
        if (!valid_) {
          c.before_time += static_cast<unsigned>(std::popcount(mask));
        } else {
          const TimeNs t = now_ns();
          for (unsigned m = mask; m != 0; m &= m - 1) {
            emit(sink, t, static_cast<std::uint32_t>(base_x_) + std::countr_zero(m), y_, pol_);
          }
        }
        base_x_ = static_cast<std::uint16_t>(base_x_ + bits);
        break;
      }
      case 0x6:  // TIME_LOW: low 12 bits of the 24-bit microsecond time
        low_ = w & 0xFFF;
        if (!valid_ && have_high_) {
          valid_ = true;
          if (!offset_set_) {
            offset_ns_ = anchor ? static_cast<TimeNs>(static_cast<std::uint64_t>(*anchor) -
                                                      (high_ | low_) * 1000)
                                : 0;
            offset_set_ = true;
          }
        }
        break;
      case 0x8: {  // TIME_HIGH: high 12 bits; a large step back is a 24-bit rollover
        const std::uint64_t t = w & 0xFFF;
        const std::uint64_t last = (high_ >> 12) & 0xFFF;
        std::uint64_t roll = high_ >> 24;
        if (have_high_ && t < last && last - t > 2048) ++roll;
        high_ = (roll << 24) | (t << 12);
        have_high_ = true;
        break;
      }
      case 0xA:  // EXT_TRIGGER
        ++c.triggers;
        break;
      case 0x7:  // CONTINUED_4
      case 0x9:  // padding
      case 0xE:  // OTHERS
      case 0xF:  // CONTINUED_12
        break;
      default:
        ++c.unknown_words;
        break;
    }
  }
}

// ---- EVT 2.0 / 2.1 ------------------------------------------------------------------------------
Evt2Decoder::Evt2Decoder(Encoding e) : enc_(e) {}

void Evt2Decoder::set_high(std::uint64_t high28) {
  const std::uint64_t last = (base_ >> 6) & 0xFFFFFFF;
  std::uint64_t roll = base_ >> 34;
  if (have_high_ && high28 < last && last - high28 > kHigh28Half) ++roll;
  base_ = (roll << 34) | (high28 << 6);
  have_high_ = true;
}

template <int kWordBytes, bool kLegacy>
void Evt2Decoder::run(const std::uint8_t* p, std::size_t words, const Sink& sink) {
  DecodeCounts& c = *sink.counts;
  for (std::size_t i = 0; i < words; ++i, p += kWordBytes) {
    // hi = type:4 ts:6 x:11 y:11 (EVT 2.0: the word; EVT 2.1: the upper half), lo = valid mask
    std::uint32_t hi, lo;
    if constexpr (kWordBytes == 4) {
      hi = ld32(p);
      lo = 1;
    } else {
      const std::uint64_t w = ld64(p);
      const std::uint64_t v = kLegacy ? std::rotl(w, 32) : w;
      hi = static_cast<std::uint32_t>(v >> 32);
      lo = static_cast<std::uint32_t>(v);
    }
    switch (hi >> 28) {
      case 0x0:    // CD_OFF / EVT_NEG
      case 0x1: {  // CD_ON / EVT_POS
        if (!have_high_) {
          c.before_time += static_cast<unsigned>(std::popcount(lo));
          break;
        }
        const TimeNs t = static_cast<TimeNs>((base_ | ((hi >> 22) & 0x3F)) * 1000);
        const std::uint32_t x = (hi >> 11) & 0x7FF, y = hi & 0x7FF;
        const bool pol = (hi >> 28) == 0x1;
        if constexpr (kWordBytes == 4) {
          emit(sink, t, x, y, pol);
        } else {
          for (std::uint32_t m = lo; m != 0; m &= m - 1) {
            emit(sink, t, x + static_cast<std::uint32_t>(std::countr_zero(m)), y, pol);
          }
        }
        break;
      }
      case 0x8:  // EVT_TIME_HIGH: time bits 6-33
        set_high(hi & 0xFFFFFFF);
        break;
      case 0xA:  // EXT_TRIGGER
        ++c.triggers;
        break;
      case 0xE:  // OTHERS
      case 0xF:  // CONTINUED
        break;
      default:
        ++c.unknown_words;
        break;
    }
  }
}

void Evt2Decoder::decode(std::span<const std::uint8_t> bytes, const Sink& sink) {
  const std::size_t wb = word_bytes(enc_);
  auto words = [&](const std::uint8_t* p, std::size_t n) {
    if (enc_ == Encoding::kEvt2) {
      run<4, false>(p, n, sink);
    } else if (enc_ == Encoding::kEvt21) {
      run<8, false>(p, n, sink);
    } else {
      run<8, true>(p, n, sink);
    }
  };
  sink.out->reserve(sink.out->size() + (enc_ == Encoding::kEvt2 ? bytes.size() / 4 : bytes.size()));
  std::size_t at = 0;
  if (partial_n_ > 0) {  // complete the word cut by the previous call
    const std::size_t take = std::min(wb - partial_n_, bytes.size());
    std::memcpy(partial_ + partial_n_, bytes.data(), take);
    partial_n_ += take;
    at = take;
    if (partial_n_ < wb) return;
    words(partial_, 1);
    partial_n_ = 0;
  }
  const std::size_t n = (bytes.size() - at) / wb;
  words(bytes.data() + at, n);
  at += n * wb;
  partial_n_ = bytes.size() - at;
  if (partial_n_ > 0) std::memcpy(partial_, bytes.data() + at, partial_n_);
}

// ---- run-time choice ----------------------------------------------------------------------------
void StreamDecoder::decode(std::span<const std::uint8_t> bytes, const Sink& sink) {
  if (enc_ != Encoding::kEvt3) {
    evt2_.decode(bytes, sink);
    return;
  }
  if (bytes.empty()) return;
  std::size_t at = 0;
  if (evt3_pending_) {
    const std::uint8_t w[2] = {evt3_byte_, bytes[0]};
    evt3_.decode(std::span<const std::uint8_t>(w, 2), sink);
    evt3_pending_ = false;
    at = 1;
  }
  const std::size_t even = (bytes.size() - at) & ~std::size_t{1};
  evt3_.decode(bytes.subspan(at, even), sink);
  if (at + even < bytes.size()) {
    evt3_byte_ = bytes[at + even];
    evt3_pending_ = true;
  }
}

// ---- RAW header ---------------------------------------------------------------------------------
namespace {

int parse_size(std::string_view s, const char* what) {
  int v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v <= 0 || v > 65536) {
    throw InputError(fmt::format("RAW header: {} '{}' is not a sensor size", what, s));
  }
  return v;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t'))
    s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

}  // namespace

RawHeader parse_raw_header(std::string_view head) {
  RawHeader h;
  std::size_t pos = 0;
  while (head.substr(pos, 2) == "% ") {
    const std::size_t nl = head.find('\n', pos);
    if (nl == std::string_view::npos) {
      throw InputError(fmt::format(
          "RAW header: a '% ' line does not end within the first {} bytes (not a RAW file, or a "
          "header cut short)",
          head.size()));
    }
    const std::string_view line = trim(head.substr(pos + 2, nl - pos - 2));
    pos = nl + 1;
    const std::size_t sp = line.find(' ');
    const std::string key(line.substr(0, sp));
    const std::string_view value = sp == std::string_view::npos ? "" : trim(line.substr(sp + 1));
    if (key == "end") break;
    if (!key.empty()) h.keys[key] = std::string(value);
  }
  h.data_offset = pos;

  // Encoding: `format` first, then `evt`.
  std::map<std::string, std::string> fopts;
  if (auto it = h.keys.find("format"); it != h.keys.end()) {
    // "EVT3;height=720;width=1280": the name, then key=value options
    std::string_view f = it->second;
    const std::string name(trim(f.substr(0, f.find(';'))));
    while (f.find(';') != std::string_view::npos) {
      f.remove_prefix(f.find(';') + 1);
      const std::string_view opt = f.substr(0, f.find(';'));
      const std::size_t eq = opt.find('=');
      if (eq != std::string_view::npos)
        fopts[std::string(trim(opt.substr(0, eq)))] = std::string(trim(opt.substr(eq + 1)));
    }
    if (name == "EVT3") {
      h.encoding = Encoding::kEvt3;
    } else if (name == "EVT2") {
      h.encoding = Encoding::kEvt2;
    } else if (name == "EVT21") {
      const std::string& e = fopts["endianness"];
      h.encoding = e == "legacy" ? Encoding::kEvt21Legacy : Encoding::kEvt21;
    } else {
      throw InputError(fmt::format(
          "RAW header: format '{}' is not supported (EVT2, EVT21, EVT3 event streams are)", name));
    }
  } else if (auto ev = h.keys.find("evt"); ev != h.keys.end()) {
    const std::string& v = ev->second;
    if (v == "3.0" || v == "3") {
      h.encoding = Encoding::kEvt3;
    } else if (v == "2.0" || v == "2") {
      h.encoding = Encoding::kEvt2;
    } else if (v == "2.1") {
      h.encoding = Encoding::kEvt21Legacy;
      h.evt21_order_stated = false;
    } else {
      throw InputError(fmt::format("RAW header: evt '{}' is not supported (2.0, 2.1, 3.0 are)", v));
    }
  }

  // Geometry: the format's, `geometry WxH`, `width`/`height`, the plugin name.
  if (fopts.count("width") != 0 && fopts.count("height") != 0) {
    h.width = parse_size(fopts["width"], "format width");
    h.height = parse_size(fopts["height"], "format height");
    h.geometry_source = "format";
  } else if (auto g = h.keys.find("geometry"); g != h.keys.end()) {
    const std::string_view v = g->second;
    const std::size_t x = v.find('x');
    if (x == std::string_view::npos)
      throw InputError(fmt::format("RAW header: geometry '{}' is not WIDTHxHEIGHT", v));
    h.width = parse_size(v.substr(0, x), "geometry width");
    h.height = parse_size(v.substr(x + 1), "geometry height");
    h.geometry_source = "geometry";
  } else if (h.keys.count("width") != 0 && h.keys.count("height") != 0) {
    h.width = parse_size(h.keys["width"], "width");
    h.height = parse_size(h.keys["height"], "height");
    h.geometry_source = "width/height";
  } else if (auto pl = h.keys.find("plugin_name"); pl != h.keys.end()) {
    if (const auto s = sensor_geometry_of_plugin(pl->second)) {
      h.width = s->first;
      h.height = s->second;
      h.geometry_source = "plugin_name " + pl->second;
    }
  }
  return h;
}

Encoding guess_evt21_order(std::span<const std::uint8_t> data) {
  const std::size_t n = std::min<std::size_t>(data.size() / 8, 4096);
  auto known = [](std::uint32_t type) {
    return type == 0x0 || type == 0x1 || type == 0x8 || type == 0xA || type == 0xE || type == 0xF;
  };
  std::size_t whole = 0, legacy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t w = ld64(data.data() + 8 * i);
    whole += known(static_cast<std::uint32_t>(w >> 60)) ? 1 : 0;
    legacy += known(static_cast<std::uint32_t>(w >> 28) & 0xF) ? 1 : 0;
  }
  return whole > legacy ? Encoding::kEvt21 : Encoding::kEvt21Legacy;
}

std::optional<std::pair<int, int>> sensor_geometry_of_plugin(std::string_view plugin_name) {
  std::string p(plugin_name);
  std::transform(p.begin(), p.end(), p.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  auto has = [&](const char* s) { return p.find(s) != std::string::npos; };
  if (has("gen31")) return std::pair{640, 480};
  if (has("genx320")) return std::pair{320, 320};
  if (has("gen4") || has("imx636") || has("imx646")) return std::pair{1280, 720};
  return std::nullopt;
}

}  // namespace aquaev::io::prophesee
