#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "aquaev/frontend/corner_detector.hpp"

namespace aquaev::frontend {
namespace {

/// A smoothed random image with some sharp blocks: corners of all strengths.
cv::Mat test_image(int seed, int w = 346, int h = 260) {
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  cv::Mat img(h, w, CV_8UC1);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 2.0);
  for (int k = 0; k < 20; ++k) {
    const int x = rng.uniform(10, w - 40), y = rng.uniform(10, h - 40);
    cv::rectangle(img, cv::Rect(x, y, rng.uniform(5, 30), rng.uniform(5, 30)),
                  cv::Scalar(rng.uniform(0, 256)), cv::FILLED);
  }
  return img;
}

cv::Mat border_mask(const cv::Mat& img, int border) {
  cv::Mat m(img.size(), CV_8UC1, cv::Scalar(0));
  m(cv::Rect(border, border, img.cols - 2 * border, img.rows - 2 * border)).setTo(255);
  return m;
}

int matched(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b, float tol) {
  int n = 0;
  for (const auto& p : a) {
    for (const auto& q : b) {
      if (std::hypot(p.x - q.x, p.y - q.y) <= tol) {
        ++n;
        break;
      }
    }
  }
  return n;
}

TEST(CornerDetector, ResponseIsOpenCvsMinEigenvalueUpToScale) {
  const cv::Mat img = test_image(1);
  CornerDetector det;
  std::vector<cv::Point2f> corners;
  det.detect(img, cv::Mat(), 10, 0.01, 5.0, 3, corners);
  cv::Mat ref;
  cv::cornerMinEigenVal(img, ref, 3, 3);
  // OpenCV scales the derivatives by 1 / (4 * block_size * 255) for 8-bit images and averages
  // nothing else: ours = ref * (4 * 3 * 255)^2 / (block pixels... ) -> compare by ratio.
  double num = 0, den = 0;
  for (int y = 10; y < img.rows - 10; ++y) {
    for (int x = 10; x < img.cols - 10; ++x) {
      num += static_cast<double>(det.response().at<float>(y, x)) * ref.at<float>(y, x);
      den += static_cast<double>(ref.at<float>(y, x)) * ref.at<float>(y, x);
    }
  }
  const double scale = num / den;
  ASSERT_GT(scale, 0.0);
  double max_rel = 0;
  double max_ref = 0;
  cv::minMaxLoc(ref, nullptr, &max_ref);
  for (int y = 10; y < img.rows - 10; ++y) {
    for (int x = 10; x < img.cols - 10; ++x) {
      const double d = det.response().at<float>(y, x) - scale * ref.at<float>(y, x);
      max_rel = std::max(max_rel, std::abs(d) / (scale * max_ref));
    }
  }
  EXPECT_LT(max_rel, 1e-4);
}

TEST(CornerDetector, SelectsTheCornersGoodFeaturesToTrackSelects) {
  for (int seed = 0; seed < 10; ++seed) {
    const cv::Mat img = test_image(seed);
    const cv::Mat mask = border_mask(img, 8);
    for (const int wanted : {25, 250}) {
      std::vector<cv::Point2f> ours, ref;
      CornerDetector det;
      det.detect(img, mask, wanted, 0.01, 12.0, 3, ours);
      cv::goodFeaturesToTrack(img, ref, wanted, 0.01, 12.0, mask, 3, false);
      ASSERT_EQ(ours.size(), ref.size()) << "seed " << seed << " wanted " << wanted;
      EXPECT_GE(matched(ours, ref, 0.5F), static_cast<int>(0.97 * ref.size()))
          << "seed " << seed << " wanted " << wanted;
    }
  }
}

TEST(CornerDetector, BreaksTiesAsOpenCvDoes) {
  // Flat rectangles on a flat background: every rectangle corner has the same response.
  cv::Mat img(120, 160, CV_8UC1, cv::Scalar(0));
  for (int k = 0; k < 6; ++k) {
    cv::rectangle(img, cv::Rect(12 + 24 * k, 20 + 8 * (k % 3), 14, 30), cv::Scalar(200),
                  cv::FILLED);
  }
  const cv::Mat mask = border_mask(img, 4);
  for (const int wanted : {5, 13, 40}) {
    std::vector<cv::Point2f> ours, ref;
    CornerDetector det;
    det.detect(img, mask, wanted, 0.01, 6.0, 3, ours);
    cv::goodFeaturesToTrack(img, ref, wanted, 0.01, 6.0, mask, 3, false);
    EXPECT_EQ(ours, ref) << "wanted " << wanted;
  }
}

TEST(CornerDetector, HonoursMaskDistanceAndCount) {
  const cv::Mat img = test_image(3);
  cv::Mat mask = border_mask(img, 8);
  mask(cv::Rect(0, 0, img.cols / 2, img.rows)).setTo(0);
  CornerDetector det;
  std::vector<cv::Point2f> c;
  det.detect(img, mask, 60, 0.01, 15.0, 3, c);
  ASSERT_EQ(c.size(), 60U);
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_GE(c[i].x, img.cols / 2);
    EXPECT_NE(mask.at<unsigned char>(cv::Point(c[i])), 0);
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GE(std::hypot(c[i].x - c[j].x, c[i].y - c[j].y), 15.0);
  }
  // Strongest first.
  for (std::size_t i = 1; i < c.size(); ++i) {
    EXPECT_GE(det.response().at<float>(cv::Point(c[i - 1])),
              det.response().at<float>(cv::Point(c[i])));
  }
  det.detect(img, mask, 0, 0.01, 15.0, 3, c);
  EXPECT_TRUE(c.empty());
  cv::Mat flat(img.size(), CV_8UC1, cv::Scalar(7));
  det.detect(flat, cv::Mat(), 10, 0.01, 15.0, 3, c);
  EXPECT_TRUE(c.empty());
  EXPECT_THROW(det.detect(cv::Mat(img.size(), CV_32FC1), cv::Mat(), 10, 0.01, 1, 3, c),
               std::exception);
}

}  // namespace
}  // namespace aquaev::frontend
