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

}  // namespace aquaev::frontend
