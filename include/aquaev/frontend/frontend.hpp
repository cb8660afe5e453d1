#pragma once
/// \file The stereo front end: left temporal tracking + left->right matching on time surfaces,
/// producing FrameTracks for the back end (paper Sec. III-D.1).

#include <vector>

#include <opencv2/core.hpp>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/frame_tracks.hpp"
#include "aquaev/frontend/feature_tracker.hpp"
#include "aquaev/frontend/options.hpp"
#include "aquaev/frontend/stereo_matcher.hpp"

namespace aquaev::frontend {

/// Counts and timings of one Frontend::process call.
struct FrontendStats {
  TrackerStats tracker;
  StereoStats stereo;
  int features = 0;        ///< features in the output
  int stereo_matched = 0;  ///< of which with a right pixel
  double pyramid_ms = 0;   ///< building the left and right pyramids
  double total_ms = 0;     ///< the whole process() call
};

/// Owns a FeatureTracker and a StereoMatcher; one process() per stereo frame.
class Frontend {
 public:
  /// rig.left is required; rig.right only when options.stereo_enabled.
  Frontend(const FrontendOptions& options, const StereoRig& rig);

  /// Processes the left/right 8-bit time surfaces (CV_8UC1, the cameras' size) at t_ns. An empty
  /// ts_right gives a monocular frame. Throws InputError on a wrong image type or size.
  /// `resume_after_hold`: the previous frames repeated the last tracks while the image stood
  /// still (FeatureTracker::process).
  FrameTracks process(TimeNs t_ns, const cv::Mat& ts_left, const cv::Mat& ts_right,
                      bool resume_after_hold = false);

  /// Stats of the last process() call.
  [[nodiscard]] const FrontendStats& stats() const { return stats_; }
  /// Where the stereo KLT of the last frame started, per output feature (for figures).
  [[nodiscard]] const std::vector<cv::Point2f>& stereo_starts() const { return starts_; }
  [[nodiscard]] const FrontendOptions& options() const { return opt_; }
  /// Forgets tracks and the disparity history (feature ids keep increasing).
  void reset();

 private:
  void check_image(const cv::Mat& image, const CameraModel& camera, const char* which) const;
  /// `image` smoothed by smooth_sigma_px into scratch (or image itself when off).
  const cv::Mat& smoothed(const cv::Mat& image, cv::Mat& scratch) const;

  FrontendOptions opt_;
  StereoRig rig_;
  PyramidSpec spec_;
  FeatureTracker tracker_;
  StereoMatcher matcher_;
  FrontendStats stats_;
  std::vector<cv::Point2f> starts_;
  cv::Mat smooth_left_, smooth_right_;
};

}  // namespace aquaev::frontend
