#include "aquaev/frontend/epipolar_offset.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace aquaev::frontend {

EpipolarOffsetEstimator::EpipolarOffsetEstimator(const EpipolarOffsetOptions& options)
    : opt_(options) {
  const auto n = static_cast<std::size_t>(std::ceil(2.0 * opt_.search_px / opt_.bin_px));
  hist_.assign(std::max<std::size_t>(n, 1), 0.0);
  frame_.assign(hist_.size(), 0.0);
  smooth_.assign(hist_.size(), 0.0);
}

void EpipolarOffsetEstimator::vote(double d) {
  if (!(std::abs(d) < opt_.search_px)) return;
  const auto i = static_cast<std::size_t>((d + opt_.search_px) / opt_.bin_px);
  if (i >= frame_.size()) return;
  frame_[i] += 1.0;
  ++frame_votes_;
}

void EpipolarOffsetEstimator::end_frame() {
  const std::size_t n = hist_.size();
  for (std::size_t i = 0; i < n; ++i) hist_[i] = (1.0 - opt_.alpha) * hist_[i] + frame_[i];
  std::fill(frame_.begin(), frame_.end(), 0.0);
  last_votes_ = frame_votes_;
  frame_votes_ = 0;
  locked_ = false;
  // Peak mass: the votes within ±peak_px of each bin (a box filter).
  const auto half = static_cast<std::ptrdiff_t>(std::lround(opt_.peak_px / opt_.bin_px));
  for (std::size_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (std::ptrdiff_t k = -half; k <= half; ++k) {
      const auto j = static_cast<std::ptrdiff_t>(i) + k;
      if (j >= 0 && j < static_cast<std::ptrdiff_t>(n)) s += hist_[static_cast<std::size_t>(j)];
    }
    smooth_[i] = s;
  }
  const double total = std::accumulate(hist_.begin(), hist_.end(), 0.0);
  if (total < opt_.min_votes) return;
  const auto best = static_cast<std::size_t>(
      std::distance(smooth_.begin(), std::max_element(smooth_.begin(), smooth_.end())));
  // Background: what a box of the same width holds if the votes outside the peak were uniform.
  const double width = static_cast<double>(2 * half + 1);
  const double outside = total - smooth_[best];
  const double background = outside / std::max(1.0, static_cast<double>(n) - width) * width;
  if (smooth_[best] < opt_.peak_ratio * background) return;
  // The peak's position: the mean of the votes in its box (bin centres).
  double sw = 0.0, swx = 0.0;
  for (std::ptrdiff_t k = -half; k <= half; ++k) {
    const auto j = static_cast<std::ptrdiff_t>(best) + k;
    if (j < 0 || j >= static_cast<std::ptrdiff_t>(n)) continue;
    const double w = hist_[static_cast<std::size_t>(j)];
    sw += w;
    swx += w * ((static_cast<double>(j) + 0.5) * opt_.bin_px - opt_.search_px);
  }
  if (sw <= 0.0) return;
  offset_px_ = swx / sw;
  locked_ = true;
}

}  // namespace aquaev::frontend
