#pragma once
/// \file Shi-Tomasi corners (the minimum eigenvalue of the structure tensor), selected as
/// cv::goodFeaturesToTrack selects them, with the scratch buffers kept between frames.

#include <cstdint>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace aquaev::frontend {

/// What cv::goodFeaturesToTrack(useHarrisDetector = false) computes, in integer arithmetic on
/// 8-bit images and without its per-call allocations (docs/frontend.md, "Detection"):
/// 3x3 Sobel derivatives, their products summed over a block_size x block_size window, the
/// smaller eigenvalue per pixel; candidates are 3x3 local maxima above quality_level x the
/// largest value under the mask; the strongest are taken first (ties: the later pixel in row
/// order, as OpenCV 4 orders them) and one closer than min_distance to a taken corner is skipped.
/// Differences from OpenCV: pixels whose window would leave the image (within 1 + block_size / 2
/// of the border) get no response instead of a reflected one, and values that OpenCV's float
/// arithmetic rounds differently can swap places.
class CornerDetector {
 public:
  /// image: CV_8UC1; mask: empty or CV_8UC1 of the same size (0 = no corner there).
  /// Appends nothing and returns an empty list when max_corners <= 0.
  void detect(const cv::Mat& image, const cv::Mat& mask, int max_corners, double quality_level,
              double min_distance, int block_size, std::vector<cv::Point2f>& corners);

  /// The last response image (CV_32FC1, the smaller eigenvalue in units of (grey levels)^2 per
  /// window pixel; 0 where none was computed). For tests.
  [[nodiscard]] const cv::Mat& response() const { return eig_; }

 private:
  cv::Mat dx_, dy_;          ///< CV_16SC1 Sobel derivatives
  cv::Mat sxx_, syy_, sxy_;  ///< CV_32SC1 horizontal window sums of the products
  cv::Mat eig_;              ///< CV_32FC1 response
  std::vector<std::int32_t> prod_xx_, prod_yy_, prod_xy_;  ///< products of one row
  std::vector<std::int32_t> col_xx_, col_yy_, col_xy_;     ///< window sums of one row
  std::vector<std::pair<float, std::int32_t>> candidates_;
  std::vector<std::vector<cv::Point2f>> grid_;
};

}  // namespace aquaev::frontend
