#pragma once
/// \file The stereo tracks of one frame drawn over the side-by-side left | right time surfaces
/// (features as circles, stereo matches as lines): `aquaev tracks` (the paper's Fig. 7) and the
/// live node's track image.

#include <string>

#include <opencv2/core.hpp>

#include "aquaev/core/frame_tracks.hpp"

namespace aquaev::viz {

/// BGR image: left | right surface (CV_8UC1 each; right may be empty for a monocular rig), each
/// feature a yellow circle on the left, each stereo match a line of `match_colour` to its circle
/// on the right, `label` (if not empty) in the top-left corner.
cv::Mat draw_stereo_tracks(const cv::Mat& ts_left, const cv::Mat& ts_right,
                           const FrameTracks& tracks, const cv::Scalar& match_colour,
                           const std::string& label);

}  // namespace aquaev::viz
