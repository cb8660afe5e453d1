#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/time.hpp"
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
