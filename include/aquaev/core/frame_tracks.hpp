#pragma once
/// \file What the front end hands the back end for one stereo frame.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "aquaev/core/types.hpp"

namespace aquaev {

/// One tracked feature in one frame. Pixels are distorted (as observed on the time surface);
/// xn_* are undistorted normalized coordinates (x/z, y/z) in the respective camera.
struct FeatureObservation {
  std::uint64_t id = 0;  ///< stable across frames while tracked
  Eigen::Vector2d uv_left = Eigen::Vector2d::Zero();
  Eigen::Vector2d xn_left = Eigen::Vector2d::Zero();
  std::optional<Eigen::Vector2d> uv_right;  ///< stereo match, if accepted
  std::optional<Eigen::Vector2d> xn_right;
  int age = 0;  ///< frames tracked so far (0 = new)
};

/// Features of one stereo frame at t_ns.
struct FrameTracks {
  TimeNs t_ns = 0;
  std::vector<FeatureObservation> features;
  /// The previous frame's tracks repeated while the image stands still (pipeline
  /// hold_when_still), not a new measurement: for the back end's blind-stretch check the time
  /// since the last measured frame counts.
  bool held = false;
  /// With `held`: the hold began on a measured image speed below the still threshold (the
  /// tracks' flow or the surface's normal speed), a stop; false: on an unknown speed (a surface
  /// too faint to measure, which may also be motion).
  bool still_measured = false;
  /// Median normal speed of the moving edges of the left image [px/s], measured from the event
  /// stamps independently of the tracks; < 0 = nothing measurable moves (or not measured).
  double image_speed_px_s = -1.0;

  [[nodiscard]] int stereo_count() const {
    int n = 0;
    for (const auto& f : features) n += f.uv_right.has_value() ? 1 : 0;
    return n;
  }
};

}  // namespace aquaev
