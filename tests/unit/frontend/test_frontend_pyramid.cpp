#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "aquaev/frontend/pyramid.hpp"

namespace aquaev::frontend {
namespace {

TEST(MotionBound, LevelsFollowTheMotionAndDecay) {
  KltOptions o;  // win 11: a level-L pyramid captures 2.75 * 2^L px; margin 2
  MotionBound m;
  EXPECT_EQ(m.levels(o), o.max_level);  // unknown motion: all levels
  m.update({0.2, 0.3, 0.5, 0.4, 0.1, 0.3, 0.2, 0.2, 0.3, 1.0});
  EXPECT_EQ(m.levels(o), 0);  // 2 x 1.0 px within 2.75 px
  m.update({2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0});
  EXPECT_EQ(m.levels(o), 1);  // 4 px needs one level up
  m.update({});               // no displacement measured: the bound stays
  EXPECT_EQ(m.levels(o), 1);
  m.update({0.1});  // motion stopped: the bound halves per frame
  EXPECT_DOUBLE_EQ(m.bound_px(), 1.0);
  EXPECT_EQ(m.levels(o), 0);
  m.update({9.0});
  EXPECT_EQ(m.levels(o), 2);  // 18 px: as far as max_level goes
  o.adaptive_levels = false;
  m.update({0.0});
  EXPECT_EQ(m.levels(o), o.max_level);
  o.adaptive_levels = true;
  m.reset();
  EXPECT_EQ(m.levels(o), o.max_level);
}

TEST(KltForwardBackward, PointsTheFewerLevelsMissAreTrackedAgain) {
  cv::RNG rng(7);
  cv::Mat a(260, 346, CV_8UC1);
  rng.fill(a, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(a, a, cv::Size(0, 0), 2.5);
  cv::normalize(a, a, 0, 255, cv::NORM_MINMAX);
  const double sx = 7.3, sy = -4.6;  // beyond what level 0 alone captures
  cv::Mat b;
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, sx, 0, 1, sy);
  cv::warpAffine(a, b, M, a.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  KltOptions o;
  const PyramidSpec spec{o.win_size, o.max_level};
  const Pyramid pa = build_pyramid(a, spec), pb = build_pyramid(b, spec);
  std::vector<cv::Point2f> p0;
  for (int y = 40; y < 220; y += 20) {
    for (int x = 40; x < 300; x += 20)
      p0.emplace_back(static_cast<float>(x), static_cast<float>(y));
  }
  const auto count_good = [&](int levels, int* retried) {
    std::vector<cv::Point2f> p1 = p0, back;
    std::vector<unsigned char> conv, ok;
    *retried = klt_forward_backward(pa, pb, p0, p1, {}, back, conv, ok, o, levels, 1.0);
    int good = 0;
    for (std::size_t i = 0; i < p0.size(); ++i) {
      const cv::Point2f d =
          p1[i] - p0[i] - cv::Point2f(static_cast<float>(sx), static_cast<float>(sy));
      if (ok[i] != 0 && d.dot(d) < 0.25F) ++good;
    }
    return good;
  };
  int retried_full = 0, retried_zero = 0;
  const int full = count_good(o.max_level, &retried_full);
  const int zero = count_good(0, &retried_zero);
  EXPECT_EQ(retried_full, 0);                                // nothing to retry with all levels
  EXPECT_GT(retried_zero, static_cast<int>(p0.size()) / 2);  // level 0 alone misses most
  EXPECT_GE(full, static_cast<int>(0.9 * p0.size()));
  EXPECT_EQ(zero, full);  // the motion exceeds what level 0 was chosen for: all tracked again
  // Without the retry's second pass the fewer levels would lose them: one level, no retry.
  KltOptions single = o;
  single.max_level = 0;
  int unused = 0;
  const Pyramid qa = build_pyramid(a, {o.win_size, 0}), qb = build_pyramid(b, {o.win_size, 0});
  std::vector<cv::Point2f> p1 = p0, back;
  std::vector<unsigned char> conv, ok;
  unused = klt_forward_backward(qa, qb, p0, p1, {}, back, conv, ok, single, 0, 1.0);
  int lost = 0;
  for (std::size_t i = 0; i < p0.size(); ++i) lost += ok[i] == 0 ? 1 : 0;
  EXPECT_EQ(unused, 0);
  EXPECT_GT(lost, static_cast<int>(p0.size()) / 2);
}

}  // namespace
}  // namespace aquaev::frontend
