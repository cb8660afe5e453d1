#pragma once
/// \file Left->right stereo matching on time surfaces with the adaptive disparity prior
/// (paper Sec. III-D.1, Eqs. 17-19) or, for the ablation, from the left pixel position (ESIO).

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "aquaev/core/camera.hpp"
#include "aquaev/frontend/disparity_prior.hpp"
#include "aquaev/frontend/epipolar_offset.hpp"
#include "aquaev/frontend/options.hpp"
#include "aquaev/frontend/pyramid.hpp"

namespace aquaev::frontend {

/// One left feature to match.
struct StereoQuery {
  std::uint64_t id = 0;
  cv::Point2f uv_left;
  Eigen::Vector2d xn_left = Eigen::Vector2d::Zero();  ///< undistorted normalized (left camera)
};

/// Result for one query.
struct StereoMatch {
  bool ok = false;
  cv::Point2f uv_right;  ///< right pixel, corrected by the epipolar offset estimate (when on)
  Eigen::Vector2d xn_right = Eigen::Vector2d::Zero();  ///< undistorted normalized (right camera)
  cv::Point2f
      start;  ///< where the right-image KLT started (p_l - d_hat, Eq. 19; p_l without prior)
};

/// Counts and timings of one StereoMatcher::match call.
struct StereoStats {
  int attempted = 0;
  int matched = 0;
  int klt_failed = 0;     ///< KLT lost the feature or it left the right image
  int fb_rejected = 0;    ///< right->left error above eps_fb_px
  int gate_rejected = 0;  ///< epipolar or depth-sign gate
  /// Epipolar offset after this frame [right px]: the signed distance of the right points from
  /// the calibrated epipolar lines that the gate is centred on (0 when not estimated).
  double epipolar_offset_px = 0.0;
  int epipolar_votes = 0;     ///< matches that voted for it in this frame
  int prior_from_id = 0;      ///< prior was the feature's own previous disparity
  int prior_from_median = 0;  ///< prior was the previous frame's median
  int prior_from_seed = 0;    ///< no match yet: seed from initial_depth_m (or zero)
  double prior_ms = 0;        ///< computing the priors and writing D_k back
  double klt_ms = 0;          ///< both KLT passes
  int klt_levels = 0;         ///< pyramid levels used (KltOptions::adaptive_levels)
  int klt_retried = 0;        ///< queries tracked again with klt.max_level after failing
};

/// Matches left features into the right time surface (KLT from p_l - d_hat, forward-backward
/// check, optional epipolar/depth gates) and keeps the accepted disparities for the next frame.
class StereoMatcher {
 public:
  StereoMatcher(const StereoOptions& options, const StereoRig& rig);

  /// Matches `queries` from the left pyramid into the right pyramid; results are in query order.
  std::vector<StereoMatch> match(const std::vector<StereoQuery>& queries, const Pyramid& left,
                                 const Pyramid& right, StereoStats& stats);

  [[nodiscard]] const DisparityPrior& prior() const { return prior_; }
  /// The current epipolar offset estimate [right px] (StereoOptions::epipolar_offset).
  [[nodiscard]] double epipolar_offset_px() const { return offset_.offset_px(); }
  /// Forgets the disparity history (the next frame starts from the seed again). The epipolar
  /// offset is a property of the calibration and is kept.
  void reset() {
    prior_.reset();
    motion_.reset();
  }

 private:
  [[nodiscard]] Eigen::Vector2f seed_disparity(const StereoQuery& q) const;
  /// Signed distance of xn_r from the epipolar line of xn_l [right px], and the line's unit
  /// normal in the right normalized plane; nullopt when the line is degenerate.
  [[nodiscard]] std::optional<double> epipolar_distance_px(const Eigen::Vector2d& xn_l,
                                                           const Eigen::Vector2d& xn_r,
                                                           Eigen::Vector2d* normal) const;
  /// The depth-sign gate (StereoOptions::require_positive_depth; true when off).
  [[nodiscard]] bool positive_depth(const Eigen::Vector2d& xn_l, const Eigen::Vector2d& xn_r) const;

  StereoOptions opt_;
  StereoRig rig_;
  Eigen::Matrix3d E_;  ///< essential matrix of the rig: xn_r^T E xn_l = 0
  DisparityPrior prior_;
  EpipolarOffsetEstimator offset_;  ///< epipolar offset estimate [right px]
  MotionBound motion_;              ///< how far the KLT moved from the priors: its levels
};

}  // namespace aquaev::frontend
