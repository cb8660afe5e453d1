#pragma once
/// \file Image pyramids shared by the temporal and the stereo KLT (built once per image).

#include <vector>

#include <opencv2/core.hpp>

#include "aquaev/frontend/options.hpp"

namespace aquaev::frontend {

/// A cv::buildOpticalFlowPyramid result (with derivatives), usable as calcOpticalFlowPyrLK input.
using Pyramid = std::vector<cv::Mat>;

/// Window and level count a pyramid must have so that both KLT option sets can use it.
struct PyramidSpec {
  int win_size = 21;
  int max_level = 3;
};

/// The spec covering both the temporal and the stereo KLT settings (largest window and levels).
PyramidSpec pyramid_spec(const KltOptions& a, const KltOptions& b);

/// Builds the pyramid of an 8-bit image (border padding of spec.win_size, with derivatives).
Pyramid build_pyramid(const cv::Mat& image, const PyramidSpec& spec);

/// About how far a KLT with `levels` pyramid levels above the image reaches:
/// win_size / 4 * 2^levels [px].
double capture_px(const KltOptions& o, int levels);

/// The motion a KLT must capture, from the displacements it found: the 90th percentile of
/// this frame's, or half the previous bound when that is larger (a bound that decays by half
/// per frame after the motion drops). Without displacements the bound is kept.
class MotionBound {
 public:
  void update(std::vector<double> displacements_px);
  /// Forget the motion: the next frame uses all levels.
  void reset() { bound_px_ = -1.0; }
  /// Levels for the next frame (KltOptions::adaptive_levels); max_level when unknown.
  [[nodiscard]] int levels(const KltOptions& o) const;
  [[nodiscard]] double bound_px() const { return bound_px_; }

 private:
  double bound_px_ = -1.0;  ///< < 0: unknown
};

/// A forward-backward KLT pair, a to b and back, both started where the caller says:
/// `p1` holds the forward starts on entry and the results on return; the backward KLT starts at
/// p1[i] + back_offset[i] (no offset when back_offset is empty) and its results go to
/// `p0_back`. `converged[i]`: both directions converged; `ok[i]`: and
/// |p0_back[i] - p0[i]| <= eps_fb_px.
/// Runs with `levels` levels, then again with o.max_level for the points that failed (a motion
/// beyond what the fewer levels capture), or for all points when the 90th percentile of the
/// displacements exceeds capture_px(levels) / level_margin (the motion the levels were chosen
/// for); returns how many were tracked again.
int klt_forward_backward(const Pyramid& a, const Pyramid& b, const std::vector<cv::Point2f>& p0,
                         std::vector<cv::Point2f>& p1, const std::vector<cv::Point2f>& back_offset,
                         std::vector<cv::Point2f>& p0_back, std::vector<unsigned char>& converged,
                         std::vector<unsigned char>& ok, const KltOptions& o, int levels,
                         double eps_fb_px);

}  // namespace aquaev::frontend
