#pragma once
/// \file Options of the stereo front end (temporal tracking on the left time surface and
/// left->right stereo matching with the adaptive disparity prior, paper Sec. III-D.1).
/// docs/frontend.md explains every field and its default.

#include "aquaev/core/params.hpp"

namespace aquaev::frontend {

/// Pyramidal Lucas-Kanade settings (cv::calcOpticalFlowPyrLK).
struct KltOptions {
  int win_size = 11;                ///< square window side [px] (docs/frontend.md: why 11)
  int max_level = 2;                ///< pyramid levels above the full image
  int max_iterations = 30;          ///< per level
  double epsilon = 0.01;            ///< stop when the update is below this [px]
  double min_eig_threshold = 1e-4;  ///< cv::calcOpticalFlowPyrLK minEigThreshold
  /// Levels from the motion (docs/frontend.md, "Pyramid levels"): a pyramid of L levels above
  /// the image captures about win_size / 4 * 2^L px; each frame uses the fewest levels that
  /// capture level_margin x the recent motion (the 90th percentile of the last frame's
  /// displacements, remembered with a halving per frame), and points that fail with fewer
  /// levels are tracked again with max_level. false: always max_level.
  bool adaptive_levels = true;
  double level_margin = 2.0;

  template <class V>
  void visit(V& v) {
    v("win_size", win_size, params::at_least(5));
    v("max_level", max_level, params::in(0, 8));
    v("max_iterations", max_iterations, params::at_least(1));
    v("epsilon", epsilon, params::positive());
    v("min_eig_threshold", min_eig_threshold, params::positive());
    v("adaptive_levels", adaptive_levels);
    v("level_margin", level_margin, params::at_least(1.0));
  }
  friend bool operator==(const KltOptions&, const KltOptions&) = default;
};

/// Left-camera feature detection and temporal tracking.
struct TrackerOptions {
  int max_features = 250;            ///< target number of tracked features per frame
  double min_distance_px = 12.0;     ///< minimum spacing between features (detection and thinning)
  double quality_level = 0.01;       ///< Shi-Tomasi quality relative to the best corner
  int block_size = 3;                ///< Shi-Tomasi structure tensor block size
  int border_px = 8;                 ///< features closer than this to the image border are dropped
  double eps_fb_px = 1.0;            ///< temporal forward-backward tolerance [px]
  bool ransac = true;                ///< fundamental-matrix RANSAC on undistorted pixels
  double ransac_threshold_px = 1.0;  ///< RANSAC inlier distance [undistorted px]
  double ransac_confidence = 0.99;
  /// Drift control: each track keeps a reference frame and position, and its frame-to-frame KLT
  /// result is refined by a KLT from that reference (started at the chained estimate); the
  /// reference moves to the current frame every `reference_span` frames. Frame-to-frame KLT on
  /// time surfaces under-estimates sub-pixel motion (about 13 % at 0.5 px/frame on uwe-sim
  /// smoke, docs/frontend.md), so chained tracks drift; this bounds the chain to one hop per
  /// span. 0 or 1: plain frame-to-frame tracking.
  int reference_span = 24;
  /// A refinement that moves the chained estimate by more than this is rejected [px] (the
  /// chained position is kept and the reference restarts there).
  double reference_max_shift_px = 4.0;
  /// Pyramid levels of the refinement KLT above the full image (0: full resolution only). More
  /// levels let it correct a chained estimate that is further off (a sparse surface
  /// under-reports motion hop by hop); at most klt.max_level.
  int reference_levels = 0;
  /// Support: a new corner needs at least this fraction of its KLT window above
  /// support_threshold (grey levels). An isolated noise dot or hot pixel is a strong Shi-Tomasi
  /// corner with 1-3 active pixels; a real edge or corner leaves a trail. 0 disables (the
  /// default: on the randomised development seeds both this and the static check below cost
  /// accuracy; docs/frontend.md). 0.08 was the value tried.
  double min_support_fraction = 0.0;
  double support_threshold = 10.0;
  /// Static tracks: a track that stayed within static_radius_px while the median flow of all
  /// tracks added up to static_motion_px is dropped (a hot pixel or a stuck noise track cannot
  /// outlive real motion). 0 disables (the default, see above); 4 was the value tried.
  double static_motion_px = 0.0;
  double static_radius_px = 0.5;
  /// Resuming after a hold (the pipeline repeated the last tracks while the image stood still,
  /// docs/pipeline.md): the tracks are found again from the one of the last `resume_span`
  /// tracked frames whose surface had the most active pixels (above support_threshold), not
  /// from the last tracked one. A stop fades the time surface while the vehicle slows down, so
  /// the last tracked image before a hold is nearly empty, and a KLT from it to the fresh
  /// surface after the stop loses almost every track (docs/frontend.md, "Resuming after a
  /// hold"). 0 (default) disables: from the last tracked frame. Off because fresh seeds
  /// 9000-9007 said so (IMU seed 9002 1.89 -> 17.74 % with it; docs/benchmarks.md).
  int resume_span = 0;
  KltOptions klt;

  template <class V>
  void visit(V& v) {
    v("max_features", max_features, params::at_least(1));
    v("min_distance_px", min_distance_px, params::positive());
    v("quality_level", quality_level, params::open_closed(0.0, 1.0));
    v("block_size", block_size, params::at_least(2));
    v("border_px", border_px, params::non_negative());
    v("eps_fb_px", eps_fb_px, params::positive());
    v("ransac", ransac);
    v("ransac_threshold_px", ransac_threshold_px, params::positive());
    v("ransac_confidence", ransac_confidence, params::open(0.0, 1.0));
    v("reference_span", reference_span, params::in(0, 64));
    v("reference_max_shift_px", reference_max_shift_px, params::positive());
    v("reference_levels", reference_levels, params::in(0, 8));
    v("min_support_fraction", min_support_fraction, params::in(0.0, 1.0));
    v("support_threshold", support_threshold, params::in(0.0, 254.0));
    v("static_motion_px", static_motion_px, params::non_negative());
    v("static_radius_px", static_radius_px, params::positive());
    v("resume_span", resume_span, params::in(0, 120));
    v.section("klt", klt);
  }
  friend bool operator==(const TrackerOptions&, const TrackerOptions&) = default;
};

/// Where the stereo KLT starts: the adaptive disparity prior (paper Eqs. 17-19) or the left
/// pixel position (ESIO's behaviour, for the ablation).
enum class PriorMode { kAdaptive, kNone };

/// Left->right stereo matching.
/// Online estimate of a constant epipolar offset: what a calibration error of the principal
/// points or of the stereo rotation about the baseline looks like in the images. The epipolar
/// gate is centred on the estimate and the right observations handed to the back end are
/// corrected by it (docs/frontend.md).
struct EpipolarOffsetOptions {
  bool enabled = true;
  /// Matches whose signed epipolar distance (from the calibrated line) is within ±search_px
  /// vote; the estimate stays within this range [px].
  double search_px = 8.0;
  double bin_px = 0.25;   ///< histogram bin width [px]
  double alpha = 0.05;    ///< decay of the vote history per frame (memory about 1/alpha frames)
  double min_votes = 50;  ///< decayed votes needed before the estimate may move
  double peak_px = 0.75;  ///< half-width of the peak's box [px]
  /// The peak box must hold this many times the votes a uniform spread would put in it.
  double peak_ratio = 3.0;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("search_px", search_px, params::positive());
    v("bin_px", bin_px, params::positive());
    v("alpha", alpha, params::open_closed(0.0, 1.0));
    v("min_votes", min_votes, params::non_negative());
    v("peak_px", peak_px, params::positive());
    v("peak_ratio", peak_ratio, params::at_least(1.0));
  }
  friend bool operator==(const EpipolarOffsetOptions&, const EpipolarOffsetOptions&) = default;
};

struct StereoOptions {
  PriorMode prior = PriorMode::kAdaptive;
  /// Seed before any match exists (first frame, after a reset): the disparity of a point at this
  /// depth along each left ray, through the rig's calibration. 0 = zero disparity. The default is
  /// a downward-looking robot's typical altitude over a pool floor (docs/frontend.md).
  double initial_depth_m = 1.0;
  double eps_fb_px = 1.0;  ///< stereo forward-backward tolerance eps_fb [px]
  /// Epipolar gate: distance of the right point from the left point's epipolar line, in
  /// undistorted right pixels, from the calibrated T_cr_cl. 0 disables.
  double max_epipolar_px = 3.0;
  bool require_positive_depth = true;  ///< reject matches whose triangulated depth is <= 0
  /// Online estimate of a constant epipolar offset (docs/frontend.md).
  EpipolarOffsetOptions epipolar_offset;
  KltOptions klt;

  template <class V>
  void visit(V& v) {
    params::choice(v, "prior", prior,
                   {{"adaptive", PriorMode::kAdaptive}, {"none", PriorMode::kNone}});
    v("initial_depth_m", initial_depth_m, params::non_negative());
    v("eps_fb_px", eps_fb_px, params::positive());
    v("max_epipolar_px", max_epipolar_px, params::non_negative());
    v("require_positive_depth", require_positive_depth);
    v.section("epipolar_offset", epipolar_offset);
    v.section("klt", klt);
  }
  friend bool operator==(const StereoOptions&, const StereoOptions&) = default;
};

/// The whole front end (`frontend:` section of the configuration).
struct FrontendOptions {
  TrackerOptions tracker;
  StereoOptions stereo;
  bool stereo_enabled = true;  ///< false: monocular output (no right pixels)
  /// Gaussian smoothing of both time surfaces before KLT and detection [px sigma]; 0 = off. A
  /// sparse surface (dim, low-contrast water: one event per pixel and edge) is a field of dots
  /// whose gradients KLT cannot follow; smoothing gives it slopes (docs/frontend.md).
  double smooth_sigma_px = 0.0;

  template <class V>
  void visit(V& v) {
    v.section("tracker", tracker);
    v.section("stereo", stereo);
    v("stereo_enabled", stereo_enabled);
    v("smooth_sigma_px", smooth_sigma_px, params::in(0.0, 5.0));
  }
  friend bool operator==(const FrontendOptions&, const FrontendOptions&) = default;
};

}  // namespace aquaev::frontend
