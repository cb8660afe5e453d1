#include "aquaev/representation/event_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "aquaev/core/time.hpp"

namespace aquaev::representation {

namespace {
constexpr TimeNs kNever = std::numeric_limits<TimeNs>::min() / 4;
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
  last_.assign(map + off_offset_, kNever);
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
  out.reserve(out.size() + in.size());
  const bool ba = opt_.enabled && opt_.background.enabled;
  const bool hot = opt_.enabled && opt_.hot_pixels.enabled;
  const TimeNs window = window_ns();
  state_.window_ms = static_cast<double>(window) * 1e-6;
  const TimeNs period = from_seconds(opt_.period_s);
  for (const Event& e : in) {
    if (e.x >= width_ || e.y >= height_) {
      ++s.out_of_bounds;
      continue;
    }
    if (ba || hot) {
      if (period_start_ns_ < 0) period_start_ns_ = e.t_ns;
      if (e.t_ns - period_start_ns_ >= period) evaluate_period(e.t_ns);
      const std::size_t i = static_cast<std::size_t>(e.y) * static_cast<std::size_t>(width_) + e.x;
      ++counts_[i];
      if (hot_[i] != 0) {
        ++s.rejected_hot;
        continue;
      }
    }
    if (ba) {
      const std::size_t c = static_cast<std::size_t>(e.y + radius_) * stride_ + (e.x + radius_) +
                            (e.polarity ? 0 : off_offset_);
      const TimeNs oldest = e.t_ns - window;
      bool supported = false;
      for (const std::ptrdiff_t o : neighbours_) {
        if (last_[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(c) + o)] >= oldest) {
          supported = true;
          break;
        }
      }
      last_[c] = std::max(last_[c], e.t_ns);
      if (!supported) {
        ++s.rejected_background;
        continue;
      }
    }
    out.push_back(e);
    ++s.kept;
  }
  last_t_ns_ = std::max(last_t_ns_, in.back().t_ns);
  return s;
}

void EventFilter::evaluate_period(TimeNs t_ns) {
  const double elapsed_s = to_seconds(t_ns - period_start_ns_);
  if (opt_.enabled && opt_.hot_pixels.enabled) mask_hot_pixels(elapsed_s);
  if (opt_.enabled && opt_.background.enabled) estimate_noise(elapsed_s);
  std::fill(counts_.begin(), counts_.end(), 0U);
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
