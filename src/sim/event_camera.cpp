#include "aquaev/sim/event_camera.hpp"

#include <algorithm>
#include <cmath>

namespace aquaev::sim {

EventCamera::EventCamera(int width, int height, const EventOptions& options, double light_level,
                         std::uint64_t seed)
    : width_(width), height_(height), options_(options), noise_rng_(derive_seed(seed, 0xE2)) {
  const std::size_t n = static_cast<std::size_t>(width) * height;
  Rng rng(derive_seed(seed, 0xE1));
  c_on_.resize(n);
  c_off_.resize(n);
  // Per-pixel mismatch: C * (1 + sigma * N(0,1)), kept above a fifth of the nominal value.
  for (std::size_t i = 0; i < n; ++i) {
    const double on = options.contrast_on * (1.0 + options.threshold_mismatch * rng.normal());
    const double off = options.contrast_off * (1.0 + options.threshold_mismatch * rng.normal());
    c_on_[i] = static_cast<float>(std::max(on, 0.2 * options.contrast_on));
    c_off_[i] = static_cast<float>(std::max(off, 0.2 * options.contrast_off));
  }
  const auto n_hot = options.hot_pixels >= 0
                         ? std::min(static_cast<std::size_t>(options.hot_pixels), n)
                         : static_cast<std::size_t>(std::llround(options.hot_pixel_fraction * n));
  while (hot_.size() < n_hot) {
    const auto p = static_cast<std::uint32_t>(rng.below(n));
    if (std::find(hot_.begin(), hot_.end(), p) == hot_.end()) {
      hot_.push_back(p);
      hot_polarity_.push_back(rng.uniform() < 0.5);
    }
  }
  ba_rate_ = options.ba_rate_hz * std::pow(std::max(light_level, 1e-3), -options.ba_light_exponent);
  refractory_ns_ = static_cast<TimeNs>(std::llround(options.refractory_us * 1e3));
}

void EventCamera::reset(const std::vector<float>& L, TimeNs t) {
  ref_ = L;
  prev_ = L;
  last_.assign(L.size(), t - refractory_ns_ - 1);
  t_prev_ = t;
  initialized_ = true;
}

void EventCamera::step(const std::vector<float>& L, TimeNs t, EventArray& out) {
  const TimeNs t0 = t_prev_;
  const double dt = static_cast<double>(t - t0);
  const std::size_t n = L.size();
  for (std::size_t i = 0; i < n; ++i) {
    const float p0 = prev_[i], p1 = L[i];
    float r = ref_[i];
    const float up = p1 - r, down = r - p1;
    if (up < c_on_[i] && down < c_off_[i]) continue;
    const bool on = up >= c_on_[i];
    const float c = on ? c_on_[i] : c_off_[i];
    const int crossings = static_cast<int>((on ? up : down) / c);
    const float span = p1 - p0;
    const auto x = static_cast<std::uint16_t>(i % width_);
    const auto y = static_cast<std::uint16_t>(i / width_);
    for (int k = 1; k <= crossings; ++k) {
      const float level = on ? r + k * c : r - k * c;
      // Linear interpolation of the log intensity between the two renders (ESIM).
      double frac = span != 0.0f ? static_cast<double>(level - p0) / span : 1.0;
      frac = std::clamp(frac, 0.0, 1.0);
      const TimeNs te = std::max(t0 + 1, t0 + static_cast<TimeNs>(std::llround(frac * dt)));
      if (te - last_[i] < refractory_ns_) continue;  // dead time: dropped, the reference moves on
      last_[i] = te;
      out.push_back(Event{te, x, y, on});
    }
    r = on ? r + crossings * c : r - crossings * c;
    ref_[i] = r;
  }
  prev_ = L;
  t_prev_ = t;
}

void EventCamera::add_noise(TimeNs t0, TimeNs t1, EventArray& out) {
  if (t1 <= t0) return;
  const double span_s = static_cast<double>(t1 - t0) * 1e-9;
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  auto emit_poisson = [&](double rate_hz, auto&& make) {
    if (rate_hz <= 0) return;
    double t = noise_rng_.exponential(rate_hz);
    while (t < span_s) {
      make(t1 - static_cast<TimeNs>(std::llround((span_s - t) * 1e9)));
      t += noise_rng_.exponential(rate_hz);
    }
  };
  // Background activity: a Poisson process over the whole array, uniform pixel and polarity.
  emit_poisson(ba_rate_ * static_cast<double>(n), [&](TimeNs te) {
    const auto p = noise_rng_.below(n);
    const bool pol = noise_rng_.uniform() < 0.5;
    out.push_back(Event{std::max(te, t0 + 1), static_cast<std::uint16_t>(p % width_),
                        static_cast<std::uint16_t>(p / width_), pol});
  });
  // Hot pixels: each fires at its own rate with a fixed polarity.
  for (std::size_t h = 0; h < hot_.size(); ++h) {
    const std::uint32_t p = hot_[h];
    const bool pol = hot_polarity_[h];
    emit_poisson(options_.hot_pixel_rate_hz, [&](TimeNs te) {
      out.push_back(Event{std::max(te, t0 + 1), static_cast<std::uint16_t>(p % width_),
                          static_cast<std::uint16_t>(p / width_), pol});
    });
  }
}

void sort_events(EventArray& events) {
  std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    if (a.t_ns != b.t_ns) return a.t_ns < b.t_ns;
    if (a.y != b.y) return a.y < b.y;
    if (a.x != b.x) return a.x < b.x;
    return a.polarity < b.polarity;
  });
}

}  // namespace aquaev::sim
