#pragma once
/// Test helpers: Prophesee EVT 2.0 / 2.1 / 3.0 encoders written from the published format
/// descriptions (docs.prophesee.ai), independent of the decoders under test, and RAW files.
/// Times are microseconds (events with t_ns = t_us * 1000); events must be sorted by time.
/// Like the sensors, the encoders emit a TIME_HIGH word for every step of the high time bits
/// between two events, so rollovers are visible to a decoder.

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "aquaev/core/types.hpp"

namespace aquaev::io::test {

/// A trigger at t_us (not a CD event).
struct Trigger {
  std::int64_t t_us = 0;
  int id = 0;
  bool value = true;
};

inline void put16(std::vector<std::uint8_t>& b, std::uint16_t w) {
  b.push_back(static_cast<std::uint8_t>(w));
  b.push_back(static_cast<std::uint8_t>(w >> 8));
}
inline void put32(std::vector<std::uint8_t>& b, std::uint32_t w) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(w >> (8 * i)));
}
inline void put64(std::vector<std::uint8_t>& b, std::uint64_t w) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(w >> (8 * i)));
}

/// EVT 3.0 words. With `vectors`, runs of events with the same (t, y, polarity) and x within
/// 12 of the run start become VECT_BASE_X + VECT_12 / VECT_8 words; otherwise ADDR_X words.
inline std::vector<std::uint8_t> encode_evt3(const EventArray& ev, bool vectors,
                                             const std::vector<Trigger>& triggers = {}) {
  std::vector<std::uint8_t> b;
  bool have_time = false;
  std::uint64_t high = 0, low = 0;  // of the 24-bit time
  std::uint64_t t_abs_high = 0;     // t_us >> 12 of the last TIME_HIGH (no wrap)
  int y = -1;
  std::size_t ti = 0;
  auto set_time = [&](std::uint64_t t_us) {
    const std::uint64_t h = t_us >> 12;
    if (!have_time) {
      put16(b, static_cast<std::uint16_t>(0x8000 | (h & 0xFFF)));
      t_abs_high = h;
    }
    while (t_abs_high < h) {  // one TIME_HIGH per step, as the sensor does
      ++t_abs_high;
      put16(b, static_cast<std::uint16_t>(0x8000 | (t_abs_high & 0xFFF)));
    }
    if (!have_time || (t_us & 0xFFF) != low || (h & 0xFFF) != high) {
      put16(b, static_cast<std::uint16_t>(0x6000 | (t_us & 0xFFF)));
    }
    have_time = true;
    high = h & 0xFFF;
    low = t_us & 0xFFF;
  };
  auto flush_triggers = [&](std::uint64_t until_us) {
    for (; ti < triggers.size() && static_cast<std::uint64_t>(triggers[ti].t_us) <= until_us;
         ++ti) {
      set_time(static_cast<std::uint64_t>(triggers[ti].t_us));
      put16(b, static_cast<std::uint16_t>(0xA000 | ((triggers[ti].id & 0xF) << 8) |
                                          (triggers[ti].value ? 1 : 0)));
    }
  };
  for (std::size_t i = 0; i < ev.size();) {
    const std::uint64_t t_us = static_cast<std::uint64_t>(ev[i].t_ns / 1000);
    flush_triggers(t_us);
    set_time(t_us);
    if (ev[i].y != y) {
      y = ev[i].y;
      put16(b, static_cast<std::uint16_t>(y & 0x7FF));
    }
    if (!vectors) {
      put16(b,
            static_cast<std::uint16_t>(0x2000 | (ev[i].polarity ? 0x800 : 0) | (ev[i].x & 0x7FF)));
      ++i;
      continue;
    }
    // a run: same time, y, polarity, x increasing within [x0, x0 + 12)
    const std::uint16_t x0 = ev[i].x;
    std::uint32_t mask = 0;
    std::size_t j = i;
    while (j < ev.size() && ev[j].t_ns / 1000 == ev[i].t_ns / 1000 && ev[j].y == ev[i].y &&
           ev[j].polarity == ev[i].polarity && ev[j].x >= x0 && ev[j].x < x0 + 12 &&
           (mask & (1u << (ev[j].x - x0))) == 0 && (j == i || ev[j].x > ev[j - 1].x)) {
      mask |= 1u << (ev[j].x - x0);
      ++j;
    }
    put16(b, static_cast<std::uint16_t>(0x3000 | (ev[i].polarity ? 0x800 : 0) | (x0 & 0x7FF)));
    if ((mask >> 8) == 0 && (i % 2 == 0)) {
      put16(b, static_cast<std::uint16_t>(0x5000 | (mask & 0xFF)));  // VECT_8
    } else {
      put16(b, static_cast<std::uint16_t>(0x4000 | (mask & 0xFFF)));  // VECT_12
    }
    i = j;
  }
  flush_triggers(~std::uint64_t{0});
  return b;
}

/// EVT 2.0 (vector = false: 32-bit words, one event each) and EVT 2.1 (vector = true: 64-bit
/// words; events with the same (t, y, polarity) and x in one 32-aligned group share a word with
/// a valid mask; legacy = the IMX636 order, the 32-bit halves swapped). The upper (EVT 2.0: the
/// only) half is type:4 ts:6 x:11 y:11; EVT_TIME_HIGH holds time bits 6-33; EXT_TRIGGER
/// ts:6 id:5 at bit 8, value at bit 0.
inline std::vector<std::uint8_t> encode_evt2x(const EventArray& ev, bool vector, bool legacy,
                                              const std::vector<Trigger>& triggers) {
  std::vector<std::uint8_t> b;
  auto word = [&](std::uint32_t hi, std::uint32_t lo) {
    if (!vector) {
      put32(b, hi);
    } else if (legacy) {
      put32(b, hi);
      put32(b, lo);
    } else {
      put32(b, lo);
      put32(b, hi);
    }
  };
  bool have = false;
  std::uint64_t high = 0;
  std::size_t ti = 0;
  auto set_high = [&](std::uint64_t t_us) {
    const std::uint64_t h = t_us >> 6;
    if (!have) {
      word(static_cast<std::uint32_t>(0x80000000u | (h & 0xFFFFFFF)), 0);
      high = h;
      have = true;
    }
    while (high < h) {  // one TIME_HIGH per step, as the sensor does
      ++high;
      word(static_cast<std::uint32_t>(0x80000000u | (high & 0xFFFFFFF)), 0);
    }
  };
  auto flush_triggers = [&](std::uint64_t until_us) {
    for (; ti < triggers.size() && static_cast<std::uint64_t>(triggers[ti].t_us) <= until_us;
         ++ti) {
      const auto t = static_cast<std::uint64_t>(triggers[ti].t_us);
      set_high(t);
      word(static_cast<std::uint32_t>((0xAu << 28) | ((t & 0x3F) << 22) |
                                      ((triggers[ti].id & 0x1F) << 8) |
                                      (triggers[ti].value ? 1 : 0)),
           0);
    }
  };
  for (std::size_t i = 0; i < ev.size();) {
    const auto t = static_cast<std::uint64_t>(ev[i].t_ns / 1000);
    flush_triggers(t);
    set_high(t);
    const std::uint32_t x0 = vector ? ev[i].x & ~31u : ev[i].x;
    std::uint32_t mask = 0;
    std::size_t j = i;
    do {
      mask |= 1u << (ev[j].x - x0);
      ++j;
    } while (vector && j < ev.size() && ev[j].t_ns / 1000 == ev[i].t_ns / 1000 &&
             ev[j].y == ev[i].y && ev[j].polarity == ev[i].polarity && (ev[j].x & ~31u) == x0 &&
             ev[j].x > ev[j - 1].x);
    word(static_cast<std::uint32_t>(((ev[i].polarity ? 1u : 0u) << 28) | ((t & 0x3F) << 22) |
                                    ((x0 & 0x7FFu) << 11) | (ev[i].y & 0x7FFu)),
         mask);
    i = j;
  }
  flush_triggers(~std::uint64_t{0});
  return b;
}

/// EVT 2.0 words (CD_OFF / CD_ON, EVT_TIME_HIGH, EXT_TRIGGER).
inline std::vector<std::uint8_t> encode_evt2(const EventArray& ev,
                                             const std::vector<Trigger>& triggers = {}) {
  return encode_evt2x(ev, false, false, triggers);
}

/// EVT 2.1 words; legacy = the IMX636 word order.
inline std::vector<std::uint8_t> encode_evt21(const EventArray& ev, bool legacy,
                                              const std::vector<Trigger>& triggers = {}) {
  return encode_evt2x(ev, true, legacy, triggers);
}

/// Writes a RAW file: the header lines (each "% ..." plus '\n'), "% end" when asked, the data.
inline void write_raw(const std::string& path, const std::vector<std::string>& header,
                      const std::vector<std::uint8_t>& data, bool end_line = true) {
  std::ofstream out(path, std::ios::binary);
  for (const auto& h : header) out << "% " << h << '\n';
  if (end_line) out << "% end\n";
  out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
}

/// Events sorted by time for a sensor of w x h: bursts of neighbouring pixels (so that the
/// vector words are used), both polarities, starting at t0_us, about `rate` events per second.
inline EventArray make_events(std::uint32_t seed, std::size_t n, int w, int h,
                              std::int64_t t0_us = 1000, double rate = 2e6) {
  EventArray ev;
  ev.reserve(n);
  std::uint64_t s = seed * 2654435761u + 1;
  auto rnd = [&s]() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<std::uint32_t>(s >> 33);
  };
  double t_us = static_cast<double>(t0_us);
  while (ev.size() < n) {
    t_us += 1e6 / rate * (1 + rnd() % 8);
    const auto t = static_cast<std::int64_t>(t_us);
    const int y = static_cast<int>(rnd() % static_cast<std::uint32_t>(h));
    int x = static_cast<int>(rnd() % static_cast<std::uint32_t>(w));
    const bool pol = (rnd() & 1) != 0;
    const int run = 1 + static_cast<int>(rnd() % 6);
    for (int k = 0; k < run && x < w && ev.size() < n; ++k) {
      ev.push_back(
          Event{t * 1000, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), pol});
      x += 1 + static_cast<int>(rnd() % 2);
    }
  }
  return ev;
}

}  // namespace aquaev::io::test
