#include "aquaev/frontend/pyramid.hpp"

#include <algorithm>

#include <opencv2/video/tracking.hpp>

namespace aquaev::frontend {

PyramidSpec pyramid_spec(const KltOptions& a, const KltOptions& b) {
  return {std::max(a.win_size, b.win_size), std::max(a.max_level, b.max_level)};
}

Pyramid build_pyramid(const cv::Mat& image, const PyramidSpec& spec) {
  Pyramid pyr;
  cv::buildOpticalFlowPyramid(image, pyr, cv::Size(spec.win_size, spec.win_size), spec.max_level,
                              /*withDerivatives=*/true);
  return pyr;
}

}  // namespace aquaev::frontend
