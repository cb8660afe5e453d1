#include "aquaev/representation/event_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "aquaev/core/time.hpp"

namespace aquaev::representation {

namespace {
constexpr TimeNs kNever = std::numeric_limits<TimeNs>::min() / 4;
// counts_: the top bit is the hot-pixel mask (hot_) of the pixel, so that the per-event loop
// reads one array; evaluate_period works on the plain counts.
constexpr std::uint32_t kHotBit = 1U << 31;
// Compact map (EventFilter::last32_): never fired.
constexpr std::int32_t kNever32 = std::numeric_limits<std::int32_t>::min();
constexpr std::int64_t kMaxCompactWindowNs = std::int64_t{1} << 30;
// Relative stamps of events are kept in [kEpochLo, kEpochHi]: the support threshold
// rel - window - 1 then stays above kNever32 for windows up to kMaxCompactWindowNs.
constexpr std::int64_t kEpochLo =
    std::int64_t{std::numeric_limits<std::int32_t>::min()} + 2 + kMaxCompactWindowNs;
constexpr std::int64_t kEpochHi = std::numeric_limits<std::int32_t>::max();
constexpr std::int64_t kEpochSlack = std::int64_t{1} << 29;  // how far time may go back [ns]

/// Whether one of the 8 neighbours of the compact-map cell c holds a stamp > threshold.
inline bool supported3x3(const std::int32_t* c, std::ptrdiff_t stride, std::int32_t threshold) {
#if defined(__SSE2__)
  // Lanes 0-2 of the rows above and below, lanes 0 and 2 of the centre row (lane 1 is the
  // pixel itself, lane 3 is outside the neighbourhood; the padding keeps every load in bounds).
  const __m128i t = _mm_set1_epi32(threshold);
  const __m128i up = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c - stride - 1));
  const __m128i mid = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c - 1));
  const __m128i down = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + stride - 1));
  const __m128i outer = _mm_or_si128(_mm_cmpgt_epi32(up, t), _mm_cmpgt_epi32(down, t));
  const int bits = (_mm_movemask_ps(_mm_castsi128_ps(outer)) & 7) |
                   (_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(mid, t))) & 5);
  return bits != 0;
#else
  const std::int32_t* u = c - stride;
  const std::int32_t* d = c + stride;
  return (u[-1] > threshold) | (u[0] > threshold) | (u[1] > threshold) | (c[-1] > threshold) |
         (c[1] > threshold) | (d[-1] > threshold) | (d[0] > threshold) | (d[1] > threshold);
#endif
}
}  // namespace

EventFilter::EventFilter(int width, int height, DenoiseOptions options)
    : width_(width),
      height_(height),
      opt_(std::move(options)),
      radius_(opt_.background.radius),
      stride_(width + 2 * opt_.background.radius) {
  for (int dy = -radius_; dy <= radius_; ++dy) {
    for (int dx = -radius_; dx <= radius_; ++dx) {
      if (dx != 0 || dy != 0) neighbours_.push_back(static_cast<std::ptrdiff_t>(dy) * stride_ + dx);
    }
  }
  reset();
}

void EventFilter::reset() {
  const std::size_t map =
      static_cast<std::size_t>(stride_) * static_cast<std::size_t>(height_ + 2 * radius_);
  off_offset_ = opt_.background.same_polarity ? map : 0;
  const auto& b = opt_.background;
  const std::int64_t max_window_ns = std::llround(std::max(b.window_ms, b.min_window_ms) * 1e6);
  compact_ = radius_ == 1 && max_window_ns <= kMaxCompactWindowNs;
  if (compact_) {
    // + 4: the 16-byte load of the row below the last one reads 2 cells past the map.
    last32_.assign(map + off_offset_ + 4, kNever32);
    last_.clear();
    keep_from_ = kEpochLo - max_window_ns;
  } else {
    last_.assign(map + off_offset_, kNever);
    last32_.clear();
  }
  based_ = false;
  base_ns_ = std::numeric_limits<TimeNs>::min() / 2;  // the first event re-bases
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  counts_.assign(n, 0);
  hot_.assign(n, 0);
  period_start_ns_ = -1;
  last_t_ns_ = -1;
  state_ = FilterState{};
  state_.window_ms = opt_.background.window_ms;
}

TimeNs EventFilter::window_ns() const {
  const auto& b = opt_.background;
  double t_ms = b.window_ms;
  if (b.adaptive && state_.noise_rate_hz > 0.0) {
    // Longest T with 1 - exp(-n r' T) <= max_noise_pass.
    const double t_noise_ms = -std::log1p(-b.max_noise_pass) / (support_rate()) * 1e3;
    t_ms = std::min(t_ms, t_noise_ms);
  }
  if (b.motion_px > 0.0 && image_speed_px_s_ > 0.0) {
    t_ms = std::min(t_ms, b.motion_px / image_speed_px_s_ * 1e3);
  }
  t_ms = std::clamp(t_ms, b.min_window_ms, b.window_ms);
  return static_cast<TimeNs>(std::llround(t_ms * 1e6));
}

FilterStats EventFilter::filter(std::span<const Event> in, EventArray& out) {
  FilterStats s;
  s.events_in = in.size();
  if (in.empty()) return s;
  // Room for every event, growing geometrically: callers that append packet after packet to
  // one array would otherwise reallocate (and copy it) on every call.
  const std::size_t need = out.size() + in.size();
  if (out.capacity() < need) out.reserve(std::max(need, 2 * out.capacity()));
  const TimeNs window = window_ns();
  state_.window_ms = static_cast<double>(window) * 1e-6;
  const bool ba = opt_.enabled && opt_.background.enabled;
  const bool hot = opt_.enabled && opt_.hot_pixels.enabled;
  if (ba && compact_) {
    if (hot) {
      filter_events<true, true, true>(in, out, s, window);
    } else {
      filter_events<true, true, false>(in, out, s, window);
    }
  } else if (ba) {
    if (hot) {
      filter_events<false, true, true>(in, out, s, window);
    } else {
      filter_events<false, true, false>(in, out, s, window);
    }
  } else if (hot) {
    filter_events<false, false, true>(in, out, s, window);
  } else {
    filter_events<false, false, false>(in, out, s, window);
  }
  last_t_ns_ = std::max(last_t_ns_, in.back().t_ns);
  return s;
}

template <bool Compact, bool Ba, bool Hot>
void EventFilter::filter_events(std::span<const Event> in, EventArray& out, FilterStats& s,
                                TimeNs window) {
  const TimeNs period = from_seconds(opt_.period_s);
  // Members in locals: the stores below (counts, maps, out) would make the compiler reload them.
  const int width = width_, height = height_;
  const auto stride = static_cast<std::size_t>(stride_);
  const std::size_t centre = (stride + 1) * static_cast<std::size_t>(radius_);
  const std::size_t off = off_offset_;
  std::uint32_t* const counts = counts_.data();
  std::int32_t* const map32 = last32_.data();
  TimeNs* const map64 = last_.data();
  // The period test below, e.t - period_start >= period, as one comparison; while the period
  // has not started (period_start_ns_ < 0, set by the first event) every event takes it.
  constexpr TimeNs kAlways = std::numeric_limits<TimeNs>::min();
  TimeNs next_period = period_start_ns_ < 0 ? kAlways : period_start_ns_ + period;
  TimeNs base = base_ns_;
  std::uint64_t out_of_bounds = 0, rejected_hot = 0, rejected_background = 0, kept = 0;
  for (const Event& e : in) {
    if (e.x >= width || e.y >= height) {
      ++out_of_bounds;
      continue;
    }
    if constexpr (Ba || Hot) {
      if (e.t_ns >= next_period) {
        if (period_start_ns_ < 0) period_start_ns_ = e.t_ns;
        if (e.t_ns - period_start_ns_ >= period) evaluate_period(e.t_ns);
        next_period = period_start_ns_ < 0 ? kAlways : period_start_ns_ + period;
      }
      const std::size_t i = static_cast<std::size_t>(e.y) * static_cast<std::size_t>(width) + e.x;
      if ((++counts[i] & kHotBit) != 0) {
        ++rejected_hot;
        continue;
      }
    }
    if constexpr (Ba) {
      const std::size_t c =
          static_cast<std::size_t>(e.y) * stride + e.x + centre + (e.polarity ? 0 : off);
      bool supported = false;
      if constexpr (Compact) {
        // last >= t - window  <=>  last - base > (t - base) - window - 1, all within int32.
        // Before the first event base_ns_ is far in the past, so the first event re-bases
        // (the difference is taken modulo 2^64: one that wraps is outside the epoch too).
        std::int64_t rel = static_cast<std::int64_t>(static_cast<std::uint64_t>(e.t_ns) -
                                                     static_cast<std::uint64_t>(base));
        if (rel < kEpochLo || rel > kEpochHi) {
          rebase(e.t_ns);
          base = base_ns_;
          rel = e.t_ns - base;
        }
        std::int32_t* cell = map32 + c;
        supported = supported3x3(cell, static_cast<std::ptrdiff_t>(stride),
                                 static_cast<std::int32_t>(rel - window - 1));
        *cell = std::max(*cell, static_cast<std::int32_t>(rel));
      } else {
        const TimeNs oldest = e.t_ns - window;
        for (const std::ptrdiff_t o : neighbours_) {
          if (map64[static_cast<std::ptrdiff_t>(c) + o] >= oldest) {
            supported = true;
            break;
          }
        }
        map64[c] = std::max(map64[c], e.t_ns);
      }
      if (!supported) {
        ++rejected_background;
        continue;
      }
    }
    out.push_back(e);
    ++kept;
  }
  s.out_of_bounds += out_of_bounds;
  s.rejected_hot += rejected_hot;
  s.rejected_background += rejected_background;
  s.kept += kept;
}

void EventFilter::rebase(TimeNs t_ns) {
  // The event at t_ns gets the relative stamp kEpochLo + kEpochSlack: the epoch then covers
  // from kEpochSlack (0.54 s) before it to 2.7 s after it.
  const TimeNs new_base = t_ns - (kEpochLo + kEpochSlack);
  if (based_) {
    // Stamps that can no longer support an event of the new epoch (windows up to the largest
    // one) become kNever32; a stamp far ahead (time went back) saturates and keeps supporting
    // every event of the epoch, as it would unshifted.
    const std::int64_t shift = new_base - base_ns_;
    constexpr std::int64_t kHigh = std::numeric_limits<std::int32_t>::max();
    for (std::int32_t& v : last32_) {
      if (v == kNever32) continue;
      const std::int64_t nv = static_cast<std::int64_t>(v) - shift;
      v = nv < keep_from_ ? kNever32 : static_cast<std::int32_t>(std::min(nv, kHigh));
    }
  }
  base_ns_ = new_base;
  based_ = true;
}

void EventFilter::evaluate_period(TimeNs t_ns) {
  const double elapsed_s = to_seconds(t_ns - period_start_ns_);
  for (std::uint32_t& c : counts_) c &= ~kHotBit;  // plain counts for the evaluation
  if (opt_.enabled && opt_.hot_pixels.enabled) mask_hot_pixels(elapsed_s);
  if (opt_.enabled && opt_.background.enabled) estimate_noise(elapsed_s);
  // The next period's counts start at 0, with the mask's flag.
  for (std::size_t i = 0; i < counts_.size(); ++i) counts_[i] = hot_[i] != 0 ? kHotBit : 0U;
  period_start_ns_ = t_ns;
}

void EventFilter::mask_hot_pixels(double elapsed_s) {
  const double min_count = opt_.hot_pixels.min_rate_hz * elapsed_s;
  int masked = 0;
  std::array<std::uint32_t, 8> nb{};
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + x;
      const std::uint32_t c = counts_[i];
      // Hysteresis: a masked pixel stays masked while it keeps firing at min_rate_hz (a busy
      // neighbourhood can hide it from the ratio test, not make it normal).
      std::uint8_t is_hot = 0;
      const bool busy = static_cast<double>(c) >= min_count && c > 0;
      if (busy && hot_[i] != 0) {
        is_hot = 1;
      } else if (busy) {
        std::size_t k = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= width_ || yy >= height_) continue;
            nb[k++] = counts_[static_cast<std::size_t>(yy) * static_cast<std::size_t>(width_) + xx];
          }
        }
        // The third-busiest neighbour: a hot pixel is alone, while a pixel at the end of a busy
        // line or the corner of a busy patch has at least three busy neighbours.
        const auto ref = nb.begin() + static_cast<std::ptrdiff_t>(k >= 3 ? k - 3 : 0);
        std::nth_element(nb.begin(), ref, nb.begin() + static_cast<std::ptrdiff_t>(k));
        is_hot = static_cast<double>(c) > opt_.hot_pixels.ratio * (static_cast<double>(*ref) + 1.0)
                     ? 1
                     : 0;
      }
      hot_[i] = is_hot;
      masked += is_hot;
    }
  }
  state_.masked_pixels = masked;
}

void EventFilter::estimate_noise(double elapsed_s) {
  // Over the period, for pixels whose 8 neighbours stayed silent: with uncorrelated noise at
  // r per pixel, P(one event) / P(none) = r T. Signal seldom fires a pixel alone (its neighbours
  // fire too), so this ratio sees the noise and hardly the signal, whatever the window.
  std::uint64_t zero = 0, one = 0;
  for (int y = 1; y + 1 < height_; ++y) {
    const std::uint32_t* up = &counts_[static_cast<std::size_t>(y - 1) * width_];
    const std::uint32_t* row = up + width_;
    const std::uint32_t* down = row + width_;
    for (int x = 1; x + 1 < width_; ++x) {
      const std::uint32_t c = row[x];
      if (c > 1) continue;
      if ((up[x - 1] | up[x] | up[x + 1] | row[x - 1] | row[x + 1] | down[x - 1] | down[x] |
           down[x + 1]) != 0)
        continue;
      (c == 0 ? zero : one) += 1;
    }
  }
  if (zero == 0 || elapsed_s <= 0.0) return;
  const double r = static_cast<double>(one) / (static_cast<double>(zero) * elapsed_s);
  const double a = state_.noise_rate_hz > 0.0 ? -std::expm1(-elapsed_s / opt_.noise_time_constant_s)
                                              : 1.0;  // the first period sets it
  state_.noise_rate_hz += a * (r - state_.noise_rate_hz);
  state_.window_ms = static_cast<double>(window_ns()) * 1e-6;
  state_.residual_noise_hz =
      state_.noise_rate_hz * -std::expm1(-support_rate() * state_.window_ms * 1e-3);
}

double EventFilter::support_rate() const {
  const double n = static_cast<double>(neighbours_.size());
  return n * state_.noise_rate_hz * (opt_.background.same_polarity ? 0.5 : 1.0);
}

}  // namespace aquaev::representation
