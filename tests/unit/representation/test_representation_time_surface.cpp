#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/representation/synthetic_events.hpp"
#include "aquaev/representation/time_surface.hpp"

namespace aquaev::representation {
namespace {

Event ev(TimeNs t, int x, int y, bool p = true) {
  return {t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), p};
}

TEST(TimeSurface, Eq1OnHandValues) {
  TimeSurface ts(4, 3);
  const TimeNs t0 = 1'700'000'000'000'000'000;  // epoch-scale stamps
  ts.update(ev(t0, 0, 0));
  ts.update(ev(t0 + from_ms(10), 1, 0));
  ts.update(ev(t0 + from_ms(20), 2, 0));
  const cv::Mat img = ts.render(t0 + from_ms(20), 10.0);
  // 255 exp(-20/10) = 34.51, 255 exp(-1) = 93.81, 255 exp(0) = 255
  EXPECT_EQ(img.at<std::uint8_t>(0, 0), 35);
  EXPECT_EQ(img.at<std::uint8_t>(0, 1), 94);
  EXPECT_EQ(img.at<std::uint8_t>(0, 2), 255);
  // Never fired -> 0.
  EXPECT_EQ(img.at<std::uint8_t>(0, 3), 0);
  EXPECT_EQ(img.at<std::uint8_t>(2, 3), 0);
  EXPECT_EQ(ts.fired_pixels(), 3u);
}

TEST(TimeSurface, NewerThanReferenceRendersFullAndNewestStampWins) {
  TimeSurface ts(2, 1);
  ts.update(ev(from_ms(50), 0, 0));
  ts.update(ev(from_ms(10), 0, 0));  // out of order: ignored (older)
  EXPECT_EQ(*ts.last_timestamp(0, 0), from_ms(50));
  const cv::Mat img = ts.render(from_ms(40), 5.0);  // event is 10 ms after t_ref
  EXPECT_EQ(img.at<std::uint8_t>(0, 0), 255);
  EXPECT_FALSE(ts.last_timestamp(1, 0).has_value());
}

TEST(TimeSurface, VectorisedDecayMatchesStdExpWithinOneLevel) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> age(0, 400'000);
  const int n = 1003;  // not a multiple of the vector width
  std::vector<std::int32_t> stamps(n);
  const std::int32_t ref = 500'000;
  for (auto& s : stamps) s = ref - age(rng);
  stamps[5] = -(1 << 30);  // never fired
  for (double tau_ms : {0.5, 3.0, 20.0, 150.0}) {
    std::vector<std::uint8_t> out(n);
    render_row_u8(stamps.data(), n, ref, static_cast<float>(-1.0 / (tau_ms * 1000.0)), out.data());
    int exact = 0;
    for (int i = 0; i < n; ++i) {
      if (i == 5) {
        EXPECT_EQ(out[i], 0);
        continue;
      }
      const double e = 255.0 * std::exp(-(ref - stamps[i]) / (tau_ms * 1000.0));
      const auto want = static_cast<int>(std::lround(e));
      EXPECT_LE(std::abs(static_cast<int>(out[i]) - want), 1) << "tau " << tau_ms << " i " << i;
      exact += out[i] == want ? 1 : 0;
    }
    EXPECT_GT(exact, n * 99 / 100);  // off by one only at rounding ties
  }
}

TEST(TimeSurface, LongStreamsRebaseWithoutLosingRecentStamps) {
  TimeSurface ts(2, 1);
  ts.update(ev(0, 0, 0));
  const TimeNs late = from_seconds(3600.0);  // an hour later: forces a re-base
  ts.update(ev(late, 1, 0));
  EXPECT_EQ(*ts.last_timestamp(1, 0), late);
  const cv::Mat img = ts.render(late + from_ms(5), 5.0);
  EXPECT_EQ(img.at<std::uint8_t>(0, 1), 94);
  EXPECT_EQ(img.at<std::uint8_t>(0, 0), 0);  // an hour old
}

TEST(TimeSurface, OutOfBoundsEventsAreCountedAndIgnored) {
  TimeSurface ts(3, 3);
  ts.update(ev(1, 3, 0));
  ts.update(ev(1, 0, 5));
  EXPECT_EQ(ts.dropped_out_of_bounds(), 2u);
  EXPECT_EQ(ts.fired_pixels(), 0u);
}

TEST(TimeSurface, PolarityModes) {
  TimeSurfaceOptions on;
  on.polarity = PolarityMode::kOn;
  TimeSurface ts_on(2, 1, on);
  ts_on.update(ev(from_ms(1), 0, 0, true));
  ts_on.update(ev(from_ms(1), 1, 0, false));
  EXPECT_EQ(ts_on.fired_pixels(), 1u);

  TimeSurfaceOptions sg;
  sg.polarity = PolarityMode::kSigned;
  TimeSurface ts_s(3, 1, sg);
  ts_s.update(ev(from_ms(10), 0, 0, true));
  ts_s.update(ev(from_ms(10), 1, 0, false));
  const cv::Mat img = ts_s.render(from_ms(10), 5.0);
  EXPECT_EQ(img.at<std::uint8_t>(0, 0), 255);  // 128 + 127
  EXPECT_EQ(img.at<std::uint8_t>(0, 1), 1);    // 128 - 127
  EXPECT_EQ(img.at<std::uint8_t>(0, 2), 128);  // never fired: neutral
}

TEST(TimeSurface, RejectsBadArguments) {
  EXPECT_THROW(TimeSurface(0, 5), InputError);
  TimeSurface ts(2, 2);
  cv::Mat out;
  EXPECT_THROW(ts.render(0, 0.0, out), InputError);
}

/// normal_speed as it was written before the integer median (hypot and a float per pixel), on
/// the stamps last_timestamp() gives; t_ref - (first event time) must be a multiple of 1 us.
std::optional<TimeSurface::NormalSpeed> reference_normal_speed(const TimeSurface& ts, TimeNs t_ref,
                                                               double window_ms, int step,
                                                               int min_samples) {
  const int w = ts.width(), h = ts.height();
  const TimeNs oldest = t_ref - static_cast<std::int64_t>(window_ms * 1e3) * 1000;
  std::vector<std::optional<TimeNs>> st(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) st[static_cast<std::size_t>(y) * w + x] = ts.last_timestamp(x, y);
  const auto at = [&](int x, int y) { return st[static_cast<std::size_t>(y) * w + x]; };
  const auto us = [&](int x, int y) { return static_cast<double>(*at(x, y) / 1000); };
  std::vector<float> speeds;
  for (int y = 1; y + 1 < h; y += step) {
    for (int x = 1; x + 1 < w; x += step) {
      bool recent = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) recent = recent && at(x + dx, y + dy) >= oldest;
      if (!recent) continue;
      // (stamps are whole microseconds from the first event: differences are exact)
      const double gx =
          ((us(x + 1, y - 1) - us(x - 1, y - 1)) + 2.0 * (us(x + 1, y) - us(x - 1, y)) +
           (us(x + 1, y + 1) - us(x - 1, y + 1))) /
          8.0;
      const double gy =
          ((us(x - 1, y + 1) - us(x - 1, y - 1)) + 2.0 * (us(x, y + 1) - us(x, y - 1)) +
           (us(x + 1, y + 1) - us(x + 1, y - 1))) /
          8.0;
      const double g = std::hypot(gx, gy);
      if (g < 1.0) continue;
      speeds.push_back(static_cast<float>(1e6 / g));
    }
  }
  if (static_cast<int>(speeds.size()) < min_samples) return std::nullopt;
  const auto mid = speeds.begin() + static_cast<std::ptrdiff_t>(speeds.size() / 2);
  std::nth_element(speeds.begin(), mid, speeds.end());
  return TimeSurface::NormalSpeed{static_cast<double>(*mid), static_cast<int>(speeds.size())};
}

void expect_same_speed(const TimeSurface& ts, TimeNs t_ref, double window_ms, int step,
                       int min_samples) {
  const auto got = ts.normal_speed(t_ref, window_ms, step, min_samples);
  const auto want = reference_normal_speed(ts, t_ref, window_ms, step, min_samples);
  ASSERT_EQ(got.has_value(), want.has_value()) << "window " << window_ms << " step " << step;
  if (!got) return;
  EXPECT_EQ(got->samples, want->samples) << "window " << window_ms << " step " << step;
  EXPECT_EQ(got->median_px_s, want->median_px_s) << "window " << window_ms << " step " << step;
}

TEST(TimeSurface, NormalSpeedEqualsTheFloatMedian) {
  constexpr TimeNs t0 = 1'700'000'000'000'000'000;
  // Moving textures (stamps on a 1 us grid: many equal |Sobel|^2, so the tie handling counts).
  for (const double v : {0.02, 0.1, 0.3, 1.5}) {
    MovingTextureOptions o;
    o.vx_px_per_ms = v;
    o.vy_px_per_ms = -v / 2.5;
    o.duration_ms = 120.0;
    o.t0_ns = t0;
    o.seed = 5;
    TimeSurface ts(o.width, o.height);
    const EventArray events = generate_moving_texture(o);
    ts.update(Event{t0, 0, 0, true});  // the base: t_ref - base is whole microseconds
    ts.update(events);
    // The batch update (one loop for the merged map) records what one update(e) each does.
    TimeSurface one_by_one(o.width, o.height);
    one_by_one.update(Event{t0, 0, 0, true});
    for (const Event& e : events) one_by_one.update(e);
    ASSERT_EQ(ts.events(), one_by_one.events());
    for (int y = 0; y < o.height; ++y)
      for (int x = 0; x < o.width; ++x)
        ASSERT_EQ(ts.last_timestamp(x, y), one_by_one.last_timestamp(x, y));
    for (const double window : {5.0, 30.0, 300.0})
      for (const int step : {1, 2, 3})
        for (const double at_ms : {60.0, 120.0})
          expect_same_speed(ts, t0 + from_ms(at_ms), window, step, 50);
  }
  // Random stamps: isolated ones, planes (gradients of whole us/px, |Sobel| = 8 exactly at 1 us/
  // px: a speed of 1e6 px/s, kept; flat: dropped), and stamps spread over 100 s (Sobel
  // components beyond 2^24 us: the full path).
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 12; ++trial) {
    TimeSurface ts(97, 61);
    ts.update(Event{t0, 0, 0, true});
    const TimeNs span = trial < 4 ? from_ms(50.0) : (trial < 8 ? from_ms(2.0) : from_ms(100000.0));
    std::uniform_int_distribution<TimeNs> dt(0, span);
    const int cx = trial % 3, cy = trial % 2;
    for (int y = 0; y < ts.height(); ++y) {
      for (int x = 0; x < ts.width(); ++x) {
        if (rng() % 10 == 0) continue;
        const TimeNs plane = (trial % 4 == 1) ? from_ms(1.0) + (cx * x + cy * y) * 1000 : 0;
        const TimeNs t = (trial % 4 == 1) ? t0 + plane : t0 + 1000 + dt(rng);
        ts.update(Event{t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), true});
      }
    }
    for (const double window : {1.0, 60.0, 200000.0})
      for (const int step : {1, 2})
        expect_same_speed(ts, t0 + span + from_ms(1.0), window, step, 5);
  }
}

TEST(TimeSurface, NormalSpeedWideningMeasuresASparseSurface) {
  // Vertical edges 24 px apart moving at 20 px/s in x; each pixel fires on a crossing with
  // probability 0.5 (a weak edge in dim water). Over 300 ms an edge sweeps 6 px and few 3x3
  // blocks have all nine pixels fired; over 1.2 s most pixels have been crossed.
  constexpr TimeNs t0 = 1'700'000'000'000'000'000;
  constexpr int kW = 346, kH = 260, kSpacing = 24;
  constexpr double kSpeed = 20.0;  // px/s
  TimeSurface ts(kW, kH);
  std::mt19937_64 rng(11);
  std::bernoulli_distribution fires(0.5);
  const double duration_s = 2.0;
  for (int x = 0; x < kW; ++x) {
    // Edge k is at x = k * spacing + speed * t: it crosses column x at t = (x - k s) / speed.
    for (int k = -kW / kSpacing - 4; k <= kW / kSpacing; ++k) {
      const double t = (x - k * kSpacing) / kSpeed;
      if (t < 0.0 || t > duration_s) continue;
      for (int y = 0; y < kH; ++y)
        if (fires(rng)) ts.update(ev(t0 + static_cast<TimeNs>(t * 1e9), x, y));
    }
  }
  const TimeNs t_ref = t0 + static_cast<TimeNs>(duration_s * 1e9);
  ASSERT_FALSE(ts.normal_speed(t_ref, 300.0).has_value());
  // Off when the longest window is the first one.
  EXPECT_FALSE(ts.normal_speed_widening(t_ref, 300.0, 300.0).has_value());
  EXPECT_FALSE(ts.normal_speed_widening(t_ref, 300.0, 599.0).has_value());
  const auto v = ts.normal_speed_widening(t_ref, 300.0, 1200.0);
  ASSERT_TRUE(v.has_value());
  EXPECT_GT(v->second, 300.0);
  EXPECT_LE(v->second, 1200.0);
  EXPECT_NEAR(v->first.median_px_s, kSpeed, 0.25 * kSpeed);
  // Where the short window suffices it is the one used, with the same result.
  const auto dense = ts.normal_speed_widening(t_ref, 1200.0, 4800.0);
  ASSERT_TRUE(dense.has_value());
  EXPECT_EQ(dense->second, 1200.0);
  EXPECT_EQ(dense->first.median_px_s, ts.normal_speed(t_ref, 1200.0)->median_px_s);
}

TEST(Undistorter, IdentityForAnUndistortedCameraAndMovesPixelsOtherwise) {
  const PinholeRadtan ideal(40, 30, 30.0, 30.0, 19.5, 14.5);
  cv::Mat in(30, 40, CV_8UC1);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) in.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(x * 5 + y);
  cv::Mat out;
  Undistorter(ideal).apply(in, out);
  EXPECT_EQ(cv::norm(in, out, cv::NORM_INF), 0.0);
  const PinholeRadtan barrel(40, 30, 30.0, 30.0, 19.5, 14.5, {-0.3, 0.05, 0.0, 0.0});
  Undistorter(barrel).apply(in, out);
  EXPECT_EQ(out.at<std::uint8_t>(14, 19), in.at<std::uint8_t>(14, 19));  // centre fixed
  EXPECT_GT(cv::norm(in, out, cv::NORM_INF), 3.0);                       // corners move
}

}  // namespace
}  // namespace aquaev::representation
