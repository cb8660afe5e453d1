// Event denoising: background-activity filter and hot-pixel masking (docs/denoising.md).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <span>

#include <gtest/gtest.h>

#include "aquaev/representation/event_filter.hpp"

namespace aquaev::representation {
namespace {

/// An event stream whose noise events are known: a moving texture (signal) merged with uniform
/// Poisson background activity (noise) of `rate_hz` per pixel.
struct Labelled {
  EventArray events;
  std::vector<bool> is_noise;
};

/// Signal: bright squares with 2 px linear ramps at their edges moving at constant image
/// velocity (each its own direction) over a dark floor, turned into events ESIM-style (log
/// intensity crossing a per-pixel threshold, timestamps interpolated between renders). Sparse
/// texture, as on an underwater floor, so that most of the sensor sees only noise.
EventArray moving_squares(double speed_px_per_ms, double duration_ms, std::uint64_t seed) {
  constexpr int kW = 346, kH = 260, kSquares = 14;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  struct Square {
    double x, y, vx, vy, half, level;
  };
  std::vector<Square> sq;
  for (int i = 0; i < kSquares; ++i) {
    const double a = 2.0 * M_PI * u01(rng);
    const double v = speed_px_per_ms * (0.6 + 0.8 * u01(rng));
    sq.push_back({20 + u01(rng) * (kW - 40), 20 + u01(rng) * (kH - 40), v * std::cos(a),
                  v * std::sin(a), 6 + 10 * u01(rng), 0.5 + 0.5 * u01(rng)});
  }
  auto log_intensity = [&](double t_ms, std::vector<float>& L) {
    L.assign(static_cast<std::size_t>(kW) * kH, static_cast<float>(std::log(0.1)));
    for (const Square& q : sq) {
      // Positions wrap around (with a margin), so the squares never leave for good.
      const double span_x = kW + 4 * q.half, span_y = kH + 4 * q.half;
      const double cx =
          std::fmod(std::fmod(q.x + q.vx * t_ms, span_x) + span_x, span_x) - 2 * q.half;
      const double cy =
          std::fmod(std::fmod(q.y + q.vy * t_ms, span_y) + span_y, span_y) - 2 * q.half;
      const int x0 = std::max(0, static_cast<int>(cx - q.half - 2));
      const int x1 = std::min(kW - 1, static_cast<int>(cx + q.half + 2));
      const int y0 = std::max(0, static_cast<int>(cy - q.half - 2));
      const int y1 = std::min(kH - 1, static_cast<int>(cy + q.half + 2));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          // Coverage by the square with a 2 px ramp (signed distance to the border).
          const double d = std::max(std::abs(x - cx), std::abs(y - cy)) - q.half;
          const double c = std::clamp(0.5 - d / 2.0, 0.0, 1.0);
          const double i = 0.1 + c * q.level;
          auto& l = L[static_cast<std::size_t>(y) * kW + x];
          l = std::max(l, static_cast<float>(std::log(i)));
        }
      }
    }
  };
  std::normal_distribution<double> mismatch(0.25, 0.02);
  std::vector<float> ref, prev, cur, thr(static_cast<std::size_t>(kW) * kH);
  for (auto& c : thr) c = static_cast<float>(std::max(0.1, mismatch(rng)));
  log_intensity(0.0, ref);
  prev = ref;
  const double dt_ms = std::min(1.0, 0.25 / speed_px_per_ms);
  EventArray out;
  for (double t = dt_ms; t <= duration_ms; t += dt_ms) {
    log_intensity(t, cur);
    for (std::size_t i = 0; i < cur.size(); ++i) {
      const float d = cur[i] - ref[i];
      const int n = static_cast<int>(std::abs(d) / thr[i]);
      for (int k = 1; k <= n; ++k) {
        const float level = ref[i] + std::copysign(k * thr[i], d);
        const double frac = std::clamp(
            static_cast<double>((level - prev[i]) / (cur[i] - prev[i] + 1e-12F)), 0.0, 1.0);
        const double te = t - dt_ms + frac * dt_ms;
        out.push_back(Event{static_cast<TimeNs>(te * 1e6), static_cast<std::uint16_t>(i % kW),
                            static_cast<std::uint16_t>(i / kW), d > 0});
      }
      ref[i] += std::copysign(n * thr[i], d);
    }
    prev = cur;
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; });
  return out;
}

Labelled make_stream(double speed_px_per_ms, double rate_hz, double duration_ms,
                     std::uint64_t seed) {
  const EventArray signal = moving_squares(speed_px_per_ms, duration_ms, seed);
  std::mt19937_64 rng(seed * 7919 + 1);
  std::exponential_distribution<double> gap(rate_hz * 346 * 260);
  std::uniform_int_distribution<int> ux(0, 345), uy(0, 259);
  EventArray noise;
  for (double t = gap(rng); t < duration_ms * 1e-3; t += gap(rng)) {
    noise.push_back(Event{static_cast<TimeNs>(t * 1e9), static_cast<std::uint16_t>(ux(rng)),
                          static_cast<std::uint16_t>(uy(rng)), (rng() & 1U) != 0});
  }
  Labelled out;
  std::size_t i = 0, j = 0;
  while (i < signal.size() || j < noise.size()) {
    const bool take_noise =
        i >= signal.size() || (j < noise.size() && noise[j].t_ns < signal[i].t_ns);
    out.events.push_back(take_noise ? noise[j++] : signal[i++]);
    out.is_noise.push_back(take_noise);
  }
  return out;
}

struct Score {
  double noise_removed = 0.0, signal_kept = 0.0;
};

/// Runs the filter packet by packet (60 Hz, as the pipeline does) and scores it after a warm-up.
Score run_filter(const Labelled& s, const DenoiseOptions& opt, double warmup_ms,
                 double image_speed_px_s = -1.0) {
  EventFilter f(346, 260, opt);
  f.set_image_speed(image_speed_px_s);
  const TimeNs packet = 16'666'667;
  std::size_t begin = 0;
  std::size_t noise = 0, noise_kept = 0, signal = 0, signal_kept = 0;
  while (begin < s.events.size()) {
    const TimeNs t_end = (s.events[begin].t_ns / packet + 1) * packet;
    std::size_t end = begin;
    while (end < s.events.size() && s.events[end].t_ns < t_end) ++end;
    EventArray kept;
    f.filter(std::span<const Event>(s.events.data() + begin, end - begin), kept);
    // kept is an ordered subsequence of the packet: walk both to label it.
    std::size_t k = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const bool was_kept = k < kept.size() && kept[k] == s.events[i];
      if (was_kept) ++k;
      if (s.events[i].t_ns < static_cast<TimeNs>(warmup_ms * 1e6)) continue;
      if (s.is_noise[i]) {
        ++noise;
        noise_kept += was_kept ? 1 : 0;
      } else {
        ++signal;
        signal_kept += was_kept ? 1 : 0;
      }
    }
    EXPECT_EQ(k, kept.size());
    begin = end;
  }
  EXPECT_GT(noise, 1000U);
  EXPECT_GT(signal, 5000U);
  return {1.0 - static_cast<double>(noise_kept) / static_cast<double>(noise),
          static_cast<double>(signal_kept) / static_cast<double>(signal)};
}

class BackgroundActivity : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(BackgroundActivity, RemovesNoiseKeepsEdges) {
  const auto [rate_hz, speed_px_per_ms] = GetParam();
  const auto s = make_stream(speed_px_per_ms, rate_hz, 1600.0, 3);
  // The pipeline tells the filter the median image speed; here it is the squares' mean speed.
  const Score sc = run_filter(s, DenoiseOptions{}, 600.0, speed_px_per_ms * 1e3);
  EXPECT_GE(sc.noise_removed, 0.90) << "rate " << rate_hz << " Hz/px";
  EXPECT_GE(sc.signal_kept, 0.95) << "speed " << speed_px_per_ms << " px/ms";
  std::printf("rate %.1f Hz/px, speed %.2f px/ms: noise removed %.3f, signal kept %.3f\n", rate_hz,
              speed_px_per_ms, sc.noise_removed, sc.signal_kept);
}

// Noise 0.2 and 1 Hz per pixel (the levels); image speeds 30 and 300 px/s (0.1 m/s at
// 1 m with f = 300 px, and ten times that).
INSTANTIATE_TEST_SUITE_P(Levels, BackgroundActivity,
                         ::testing::Combine(::testing::Values(0.2, 1.0),
                                            ::testing::Values(0.03, 0.3)));

TEST(BackgroundActivity, NoiseEstimateTracksTheRate) {
  for (const double rate : {0.2, 1.0}) {
    const auto s = make_stream(0.1, rate, 3000.0, 11);
    EventFilter f(346, 260, DenoiseOptions{});
    EventArray kept;
    f.filter(s.events, kept);
    // An upper bound by construction (unsupported signal counts as noise), and close to it.
    EXPECT_GT(f.state().noise_rate_hz, 0.8 * rate);
    EXPECT_LT(f.state().noise_rate_hz, 1.5 * rate);
  }
}

TEST(BackgroundActivity, AdaptiveWindowShrinksWithNoise) {
  DenoiseOptions opt;
  const auto quiet = make_stream(0.1, 0.05, 2000.0, 5);
  const auto noisy = make_stream(0.1, 2.0, 2000.0, 5);
  EventFilter fq(346, 260, opt), fn(346, 260, opt);
  EventArray kept;
  fq.filter(quiet.events, kept);
  fn.filter(noisy.events, kept);
  EXPECT_LT(fn.state().window_ms, fq.state().window_ms);
  EXPECT_LE(fq.state().window_ms, opt.background.window_ms);
  EXPECT_GE(fn.state().window_ms, opt.background.min_window_ms);
  // At 2 Hz the window is the one that lets max_noise_pass of the noise through (8 neighbours,
  // half of the noise has the event's polarity).
  const double n = 8.0 * 0.5;
  const double expected_ms =
      -std::log1p(-opt.background.max_noise_pass) / (n * fn.state().noise_rate_hz) * 1e3;
  EXPECT_NEAR(fn.state().window_ms, expected_ms, 0.05 * expected_ms);
}

TEST(BackgroundActivity, DisabledKeepsEverything) {
  DenoiseOptions opt;
  opt.enabled = false;
  const auto s = make_stream(0.1, 1.0, 500.0, 2);
  EventFilter f(346, 260, opt);
  EventArray kept;
  const FilterStats st = f.filter(s.events, kept);
  EXPECT_EQ(kept.size(), s.events.size());
  EXPECT_EQ(st.kept, s.events.size());
}

TEST(BackgroundActivity, OutOfBoundsCounted) {
  EventFilter f(10, 10, DenoiseOptions{});
  const EventArray in{{1000, 3, 3, true}, {2000, 12, 3, true}, {3000, 3, 10, false}};
  EventArray kept;
  const FilterStats st = f.filter(in, kept);
  EXPECT_EQ(st.out_of_bounds, 2U);
}

/// The background-activity filter as written before the compact 32-bit map: absolute 64-bit
/// stamps, the neighbours read one by one. The compact map must keep exactly the same events.
class ReferenceBackground {
 public:
  ReferenceBackground(int w, int h, const BackgroundFilterOptions& o)
      : w_(w), h_(h), r_(o.radius), stride_(w + 2 * o.radius) {
    for (int dy = -r_; dy <= r_; ++dy)
      for (int dx = -r_; dx <= r_; ++dx)
        if (dx != 0 || dy != 0) nb_.push_back(static_cast<std::ptrdiff_t>(dy) * stride_ + dx);
    const std::size_t map = static_cast<std::size_t>(stride_) * (h + 2 * r_);
    off_ = o.same_polarity ? map : 0;
    last_.assign(map + off_, std::numeric_limits<TimeNs>::min() / 4);
  }
  void filter(std::span<const Event> in, TimeNs window, EventArray& out) {
    for (const Event& e : in) {
      if (e.x >= w_ || e.y >= h_) continue;
      const std::size_t c =
          static_cast<std::size_t>(e.y + r_) * stride_ + (e.x + r_) + (e.polarity ? 0 : off_);
      bool supported = false;
      for (const std::ptrdiff_t o : nb_)
        supported = supported || last_[static_cast<std::size_t>(c + o)] >= e.t_ns - window;
      last_[c] = std::max(last_[c], e.t_ns);
      if (supported) out.push_back(e);
    }
  }

 private:
  int w_, h_, r_, stride_;
  std::size_t off_ = 0;
  std::vector<std::ptrdiff_t> nb_;
  std::vector<TimeNs> last_;
};

/// The window EventFilter::filter uses for its next call (the formula of window_ns()).
TimeNs expected_window(const BackgroundFilterOptions& b, double noise_rate_hz, double speed) {
  double t_ms = b.window_ms;
  if (b.adaptive && noise_rate_hz > 0.0) {
    const double n = ((2 * b.radius + 1) * (2 * b.radius + 1) - 1) * noise_rate_hz *
                     (b.same_polarity ? 0.5 : 1.0);
    t_ms = std::min(t_ms, -std::log1p(-b.max_noise_pass) / n * 1e3);
  }
  if (b.motion_px > 0.0 && speed > 0.0) t_ms = std::min(t_ms, b.motion_px / speed * 1e3);
  return std::llround(std::clamp(t_ms, b.min_window_ms, b.window_ms) * 1e6);
}

/// A hard stream for the stamp maps: a moving texture with noise at an absolute start time like
/// a recording's, forward gaps of 0.3-5 s (re-basing, stamps too old to matter), events a little
/// out of order, out-of-bounds events, the sensor's borders and pairs of neighbours exactly one
/// window (and one window + 1 ns) apart.
EventArray hard_stream(EventArray events, std::uint64_t seed, TimeNs pair_gap) {
  std::mt19937_64 rng(seed);
  const TimeNs t0 = 1'700'000'000'000'000'000;
  TimeNs shift = t0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    if (i % 40000 == 39999)
      shift += std::uniform_int_distribution<TimeNs>(300'000'000, 5'000'000'000)(rng);
    events[i].t_ns += shift;
  }
  for (std::size_t i = 0; i + 1 < events.size(); i += 97) {
    events[i].t_ns -= std::uniform_int_distribution<TimeNs>(0, 1'000'000)(rng);  // late
    if (i % 3 == 0) std::swap(events[i], events[i + 1]);
  }
  for (std::size_t i = 500; i + 3 < events.size(); i += 1777) {
    const Event e = events[i];
    const auto x = static_cast<std::uint16_t>(std::uniform_int_distribution<int>(0, 345)(rng));
    const auto y = static_cast<std::uint16_t>(i % 3 == 0 ? 0 : (i % 3 == 1 ? 259 : 100));
    const std::uint16_t xb = (i % 5 == 0) ? 0 : (i % 5 == 1 ? 345 : x);
    events[i + 1] = Event{e.t_ns, 400, y, true};  // out of bounds
    events[i + 2] = Event{e.t_ns, xb, y, e.polarity};
    const std::uint16_t xn = xb == 345 ? 344 : static_cast<std::uint16_t>(xb + 1);
    events[i + 3] = Event{e.t_ns + pair_gap + (i % 2 == 0 ? 0 : 1), xn, y, e.polarity};
  }
  return events;
}

struct CompactCase {
  const char* name;
  BackgroundFilterOptions background;
};

TEST(BackgroundActivity, CompactMapKeepsTheSameEventsAsSixtyFourBitStamps) {
  std::vector<CompactCase> cases;
  BackgroundFilterOptions b;
  cases.push_back({"defaults", b});
  b.adaptive = false;
  b.motion_px = 0.0;
  b.window_ms = 10.0;
  cases.push_back({"fixed 10 ms", b});
  b.same_polarity = false;
  cases.push_back({"both polarities", b});
  b = BackgroundFilterOptions{};
  b.window_ms = 1000.0;  // the longest windows of the compact map
  cases.push_back({"1 s", b});
  b.window_ms = 2000.0;  // beyond: 64-bit stamps
  cases.push_back({"2 s", b});
  b = BackgroundFilterOptions{};
  b.radius = 2;
  cases.push_back({"radius 2", b});
  const EventArray base[2] = {make_stream(0.3, 1.0, 1500.0, 31).events,
                              make_stream(0.3, 1.0, 1500.0, 32).events};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    DenoiseOptions opt;
    opt.hot_pixels.enabled = false;
    opt.background = c.background;
    const TimeNs gap =
        c.background.adaptive ? 2'000'000 : std::llround(c.background.window_ms * 1e6);
    for (const std::uint64_t seed : {0U, 1U}) {
      const EventArray events = hard_stream(base[seed], seed, gap);
      EventFilter f(346, 260, opt);
      ReferenceBackground ref(346, 260, c.background);
      EventArray kept, expected;
      std::size_t total = 0;
      int k = 0;
      for (std::size_t i = 0; i < events.size(); i += 3001, ++k) {
        const double speed = (k % 4 == 0) ? -1.0 : 40.0 + 150.0 * (k % 7);
        f.set_image_speed(speed);
        const TimeNs window = expected_window(c.background, f.state().noise_rate_hz, speed);
        const std::span<const Event> packet(events.data() + i,
                                            std::min<std::size_t>(3001, events.size() - i));
        kept.clear();
        expected.clear();
        f.filter(packet, kept);
        ref.filter(packet, window, expected);
        ASSERT_EQ(kept, expected) << "packet " << k;
        total += kept.size();
      }
      EXPECT_GT(total, events.size() / 4);
      EXPECT_LT(total, events.size() * 99 / 100);
    }
  }
}

/// Planted hot pixels (fixed rate, fixed polarity) on top of a moving texture.
EventArray with_hot_pixels(EventArray events, const std::vector<std::pair<int, int>>& hot,
                           double rate_hz, double duration_ms) {
  std::mt19937_64 rng(99);
  for (const auto& [x, y] : hot) {
    std::exponential_distribution<double> gap(rate_hz);
    for (double t = gap(rng); t < duration_ms * 1e-3; t += gap(rng)) {
      events.push_back(Event{static_cast<TimeNs>(t * 1e9), static_cast<std::uint16_t>(x),
                             static_cast<std::uint16_t>(y), true});
    }
  }
  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; });
  return events;
}

TEST(HotPixels, MaskedEventsAreRejectedAndTheRestFilteredAsWithoutTheMask) {
  // One event per call, so that masked() after the call is the mask the event met; the
  // reference is the 64-bit BA filter on the events of unmasked pixels.
  const std::vector<std::pair<int, int>> hot{{40, 40}, {200, 100}, {0, 0}, {345, 259}};
  const auto s = make_stream(0.2, 0.3, 1200.0, 4);
  const EventArray events = with_hot_pixels(s.events, hot, 300.0, 1200.0);
  const DenoiseOptions opt;
  EventFilter f(346, 260, opt);
  ReferenceBackground ref(346, 260, opt.background);
  EventArray kept, expected;
  std::size_t masked_events = 0;
  for (const Event& e : events) {
    const TimeNs window = expected_window(opt.background, f.state().noise_rate_hz, -1.0);
    f.filter(std::span<const Event>(&e, 1), kept);
    if (f.masked(e.x, e.y)) {
      ++masked_events;
    } else {
      ref.filter(std::span<const Event>(&e, 1), window, expected);
    }
  }
  EXPECT_GT(masked_events, 500U);
  EXPECT_EQ(kept, expected);
}

TEST(HotPixels, PlantedHotPixelsAreMasked) {
  const std::vector<std::pair<int, int>> hot{{10, 10},  {100, 50}, {200, 130}, {300, 200},
                                             {50, 240}, {170, 20}, {330, 100}};
  auto is_hot = [&](const Event& e) {
    return std::any_of(hot.begin(), hot.end(),
                       [&](const auto& h) { return e.x == h.first && e.y == h.second; });
  };
  for (const double rate_hz : {50.0, 200.0, 2000.0}) {
    auto s = make_stream(0.2, 0.3, 1600.0, 4);
    const EventArray events = with_hot_pixels(s.events, hot, rate_hz, 1600.0);
    EventFilter f(346, 260, DenoiseOptions{});
    EventArray kept;
    f.filter(events, kept);
    // After the first evaluation (0.5 s) hardly anything of a hot pixel reaches the output (a
    // square passing over one hides it for a period: its neighbours are busy then).
    const TimeNs after = 550'000'000;
    std::size_t hot_in = 0, hot_out = 0;
    for (const Event& e : events) hot_in += e.t_ns > after && is_hot(e) ? 1 : 0;
    for (const Event& e : kept) hot_out += e.t_ns > after && is_hot(e) ? 1 : 0;
    EXPECT_LT(static_cast<double>(hot_out), 0.1 * static_cast<double>(hot_in)) << rate_hz << " Hz";
    int planted = 0;
    for (const auto& [x, y] : hot) planted += f.masked(x, y) ? 1 : 0;
    EXPECT_GE(planted, static_cast<int>(hot.size()) - 1) << rate_hz << " Hz";
    EXPECT_EQ(f.state().masked_pixels, planted) << "false alarms at " << rate_hz << " Hz";
  }
}

TEST(HotPixels, BusyEdgesRaiseNoFalseAlarm) {
  // Fast texture (every pixel busy) and a stationary flickering band two pixels wide (a caustic
  // line): dense, but dense in the neighbours too.
  auto s = make_stream(0.6, 0.2, 1500.0, 8);
  EventArray events = s.events;
  std::mt19937_64 rng(5);
  std::exponential_distribution<double> gap(400.0);
  for (int y = 40; y < 220; ++y) {
    for (int x = 150; x < 152; ++x) {
      for (double t = gap(rng); t < 1.5; t += gap(rng)) {
        events.push_back(Event{static_cast<TimeNs>(t * 1e9), static_cast<std::uint16_t>(x),
                               static_cast<std::uint16_t>(y), (rng() & 1U) != 0});
      }
    }
  }
  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; });
  EventFilter f(346, 260, DenoiseOptions{});
  EventArray kept;
  f.filter(events, kept);
  EXPECT_EQ(f.state().masked_pixels, 0);
}

TEST(HotPixels, ReleasedWhenTheyCalmDown) {
  const std::vector<std::pair<int, int>> hot{{60, 60}};
  auto s = make_stream(0.2, 0.3, 3000.0, 4);
  EventArray events = with_hot_pixels(s.events, hot, 500.0, 1000.0);  // hot for the first second
  EventFilter f(346, 260, DenoiseOptions{});
  EventArray kept;
  const auto mid = std::find_if(events.begin(), events.end(),
                                [](const Event& e) { return e.t_ns > 800'000'000; });
  f.filter(std::span<const Event>(events.data(), static_cast<std::size_t>(mid - events.begin())),
           kept);
  EXPECT_TRUE(f.masked(60, 60));
  f.filter(std::span<const Event>(&*mid, static_cast<std::size_t>(events.end() - mid)), kept);
  EXPECT_FALSE(f.masked(60, 60));
}

}  // namespace
}  // namespace aquaev::representation
