#pragma once
/// \file Options of the back end (the `backend` section of the configuration). Defaults and
/// meaning are documented in docs/backend.md.

#include <cstdint>

#include "aquaev/core/params.hpp"

namespace aquaev::backend {

/// Which stereo observation of a track gives its depth (paper Sec. III-D.2).
enum class TriangulationMode {
  kLatestFirst,  ///< walk the history newest -> oldest, use the most recent valid stereo match
  kFirstOnly,    ///< ESIO baseline: only the first observation of the track may give its depth
};

/// Two-view (stereo) triangulation and its acceptance gates.
struct TriangulationOptions {
  TriangulationMode mode = TriangulationMode::kLatestFirst;
  double z_min_m = 0.2;        ///< depth gate (left camera z) lower bound [m]
  double z_max_m = 20.0;       ///< depth gate upper bound [m]
  double max_reproj_px = 2.0;  ///< both-view reprojection gate [px]

  template <class V>
  void visit(V& v) {
    params::choice(v, "mode", mode,
                   {{"latest_first", TriangulationMode::kLatestFirst},
                    {"first_only", TriangulationMode::kFirstOnly}});
    v("z_min_m", z_min_m, params::positive());
    v("z_max_m", z_max_m, params::positive());
    v("max_reproj_px", max_reproj_px, params::positive());
  }
  friend bool operator==(const TriangulationOptions&, const TriangulationOptions&) = default;
};

/// IMU pre-integration.
struct ImuOptions {
  double gravity_mps2 = 9.81;           ///< magnitude of gravity [m/s^2]
  double repropagate_gyro_bias = 2e-3;  ///< re-integrate when bg moved more than this [rad/s]
  double repropagate_acc_bias = 5e-2;   ///< re-integrate when ba moved more than this [m/s^2]
  double noise_scale = 1.0;             ///< multiplies the rig's noise densities
  /// Prior on the biases at the IMU alignment (held in the gauge, then in the marginalisation
  /// prior) [m/s^2], [rad/s]; 0 = none. Without it a gravity direction error of the short
  /// alignment window is absorbed by b_a (docs/backend.md).
  double acc_bias_prior_sigma = 0.2;
  double gyro_bias_prior_sigma = 0.02;

  template <class V>
  void visit(V& v) {
    v("gravity_mps2", gravity_mps2, params::positive());
    v("repropagate_gyro_bias", repropagate_gyro_bias, params::positive());
    v("repropagate_acc_bias", repropagate_acc_bias, params::positive());
    v("noise_scale", noise_scale, params::positive());
    v("acc_bias_prior_sigma", acc_bias_prior_sigma, params::non_negative());
    v("gyro_bias_prior_sigma", gyro_bias_prior_sigma, params::non_negative());
  }
  friend bool operator==(const ImuOptions&, const ImuOptions&) = default;
};

/// Robust kernel on the reprojection residuals.
enum class RobustLoss { kNone, kHuber, kCauchy };

/// Ceres solve of the sliding window.
struct SolverOptions {
  int max_iterations = 8;  ///< Levenberg-Marquardt iterations per solve
  /// Wall-clock budget of one frame's solves together [s] (the local step, an escalation, the
  /// window solve and its re-solve after outliers): each solve gets what the earlier ones left,
  /// and the optional re-solves are skipped once it is spent. Serial mode: unlimited.
  double max_solve_time_s = 0.05;
  int num_threads = 1;  ///< 1 keeps the result deterministic
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_px = 1.5;  ///< robust kernel scale [px]
  /// Reprojection noise [px]: sets the weight of vision against the IMU. 1.5 is VINS-Mono's value
  /// and close to the post-solve residual RMS of keyframes (1.1-1.5 px, docs/backend.md).
  double pixel_sigma = 1.5;
  bool solve_every_frame =
      false;  ///< false: full window solve on keyframes, a local step otherwise
  /// Local step with an IMU: the previous frame's velocity and biases move with the newest state
  /// (false: held, which pins the newest pose to dead reckoning from them).
  bool local_free_velocity = true;
  /// A local step leaving more than this fraction of outliers, or a larger RMS [px], is redone as
  /// a full window solve before any observation is removed (1 / a huge value: never).
  double escalate_outlier_ratio = 0.2;
  double escalate_rms_px = 3.0;

  template <class V>
  void visit(V& v) {
    v("max_iterations", max_iterations, params::at_least(1));
    v("max_solve_time_s", max_solve_time_s, params::positive());
    v("num_threads", num_threads, params::at_least(1));
    params::choice(v, "loss", loss,
                   {{"none", RobustLoss::kNone},
                    {"huber", RobustLoss::kHuber},
                    {"cauchy", RobustLoss::kCauchy}});
    v("loss_scale_px", loss_scale_px, params::positive());
    v("pixel_sigma", pixel_sigma, params::positive());
    v("solve_every_frame", solve_every_frame);
    v("local_free_velocity", local_free_velocity);
    v("escalate_outlier_ratio", escalate_outlier_ratio, params::in(0.0, 1.0));
    v("escalate_rms_px", escalate_rms_px, params::positive());
  }
  friend bool operator==(const SolverOptions&, const SolverOptions&) = default;
};

/// What happens to the landmarks anchored in a marginalised keyframe
/// (WindowOptions::marginalized_landmarks).
enum class MarginalizedLandmarks { kRestart, kReanchor };

/// What a post-solve outlier removes (WindowOptions::outlier_policy).
enum class OutlierPolicy { kObservation, kLandmark };

/// Sliding window and keyframe policy.
struct WindowOptions {
  int size = 10;                       ///< keyframes kept in the window
  double keyframe_parallax_px = 10.0;  ///< mean parallax to the last keyframe that makes a keyframe
  int keyframe_min_tracks = 40;        ///< fewer tracks shared with the last keyframe -> keyframe
  int max_landmarks = 250;   ///< landmarks in a solve (newest frame's first, then most observed)
  int min_observations = 2;  ///< observations (incl. stereo) for a landmark to enter a solve
  bool marginalize = true;   ///< false: drop the oldest keyframe without a prior
  double keyframe_max_interval_s = 1.0;  ///< a keyframe at least this often [s]
  double outlier_px = 5.0;    ///< after a solve, a landmark with a larger error loses its depth
  double gauge_weight = 1e3;  ///< sqrt information of the first pose's prior [1/m, 1/rad]
  /// What a residual above outlier_px removes. kObservation (default): only that observation;
  /// when it is the newest frame's, the landmark is split (older observations dropped, depth
  /// re-seeded from the newest stereo match): feature tracks on time surfaces drift slowly, so
  /// the old end of a long track is the wrong one (docs/backend.md). kLandmark: the landmark loses
  /// its depth and keeps its observations (the behaviour before).
  OutlierPolicy outlier_policy = OutlierPolicy::kObservation;
  /// After outliers were removed from a full solve, solve once more (the failure check then sees
  /// the cleaned window).
  bool resolve_after_outliers = true;
  /// Landmarks anchored in a marginalised keyframe: kRestart (default) keeps only their newest
  /// observation and re-seeds them as new landmarks, since all their window observations went
  /// into the prior; kReanchor re-expresses them in the nearest remaining frame (VINS-style; it
  /// counts those observations twice: 3.4x the ATE on ideal stereo-only tracks,
  /// docs/backend.md).
  MarginalizedLandmarks marginalized_landmarks = MarginalizedLandmarks::kRestart;

  template <class V>
  void visit(V& v) {
    v("size", size, params::at_least(2));
    v("keyframe_parallax_px", keyframe_parallax_px, params::non_negative());
    v("keyframe_min_tracks", keyframe_min_tracks, params::non_negative());
    v("max_landmarks", max_landmarks, params::at_least(1));
    v("min_observations", min_observations, params::at_least(1));
    v("marginalize", marginalize);
    v("keyframe_max_interval_s", keyframe_max_interval_s, params::positive());
    v("outlier_px", outlier_px, params::positive());
    v("gauge_weight", gauge_weight, params::positive());
    params::choice(
        v, "outlier_policy", outlier_policy,
        {{"observation", OutlierPolicy::kObservation}, {"landmark", OutlierPolicy::kLandmark}});
    v("resolve_after_outliers", resolve_after_outliers);
    params::choice(v, "marginalized_landmarks", marginalized_landmarks,
                   {{"restart", MarginalizedLandmarks::kRestart},
                    {"reanchor", MarginalizedLandmarks::kReanchor}});
  }
  friend bool operator==(const WindowOptions&, const WindowOptions&) = default;
};

/// How the IMU enters at the start (InitOptions::imu_start).
enum class ImuStart {
  /// Roll and pitch from the accelerometer (level_window_s), IMU factors from the first frame;
  /// the velocity is estimated by the window with a weak prior (velocity_prior_sigma_mps).
  kLevel,
  /// Stereo-only poses first, then a visual-inertial alignment of gyro bias, velocities and
  /// gravity after imu_alignment_frames window frames (the behaviour before; no poses before it
  /// unless report_before_alignment).
  kAlign,
};

/// (Re-)initialisation: stereo map + PnP, and with an IMU a levelled start or a visual-inertial
/// alignment.
struct InitOptions {
  ImuStart imu_start = ImuStart::kLevel;
  /// kLevel: sigma of the prior on the first frame's velocity (mean: 0 at the start, the carried
  /// velocity after a restart) [m/s]; 0 = none.
  double velocity_prior_sigma_mps = 0.5;
  int min_stereo_points = 20;      ///< triangulated stereo points needed in the first frame
  int imu_alignment_frames = 5;    ///< window frames of visual tracking before the IMU alignment
  int pnp_min_inliers = 12;        ///< PnP RANSAC inliers that accept a pose
  double pnp_reproj_px = 3.0;      ///< PnP RANSAC inlier threshold [px]
  int pnp_iterations = 100;        ///< PnP RANSAC iterations
  std::int64_t pnp_seed = 12345;   ///< RANSAC random seed (fixed: deterministic results)
  double max_gravity_error = 0.3;  ///< | |g_est| - g | / g above this rejects the alignment
  /// With an IMU: the first pose's roll and pitch come from the mean accelerometer reading over
  /// this span before the first frame (0 = start level with the body frame). The visual-only
  /// poses before the alignment are then already close to gravity-aligned.
  double level_window_s = 0.2;
  /// With an IMU: report the stereo-only poses computed before the visual-inertial alignment
  /// (state `initializing`, pose valid). false = no poses until the alignment succeeds.
  bool report_before_alignment = false;
  /// Stereo only: a restart after a failure extrapolates the last good pose with its velocity
  /// for at most this long [s] (then the pose stays where it was).
  double max_extrapolation_s = 1.0;

  template <class V>
  void visit(V& v) {
    params::choice(v, "imu_start", imu_start,
                   {{"level", ImuStart::kLevel}, {"align", ImuStart::kAlign}});
    v("velocity_prior_sigma_mps", velocity_prior_sigma_mps, params::non_negative());
    v("min_stereo_points", min_stereo_points, params::at_least(3));
    v("imu_alignment_frames", imu_alignment_frames, params::at_least(2));
    v("pnp_min_inliers", pnp_min_inliers, params::at_least(4));
    v("pnp_reproj_px", pnp_reproj_px, params::positive());
    v("pnp_iterations", pnp_iterations, params::at_least(1));
    v("pnp_seed", pnp_seed, params::at_least(1));
    v("max_gravity_error", max_gravity_error, params::positive());
    v("level_window_s", level_window_s, params::non_negative());
    v("report_before_alignment", report_before_alignment);
    v("max_extrapolation_s", max_extrapolation_s, params::non_negative());
  }
  friend bool operator==(const InitOptions&, const InitOptions&) = default;
};

/// Failure detection thresholds; a failure resets the estimator (re-initialisation).
struct FailureOptions {
  /// Landmarks with depth seen in the newest frame. Below this the frame has failed. After a
  /// blind stretch (no tracked frame for longer than max_blind_s, or max_blind_imu_s with active
  /// IMU factors) only landmarks anchored in earlier frames count: ones seeded in the newest frame
  /// say nothing about its pose, which is then a pure prediction.
  int min_tracked_landmarks = 8;
  double max_blind_s = 0.1;        ///< [s] stereo only: longer without a tracked frame = blind
  double max_blind_imu_s = 1.0;    ///< [s] with active IMU factors (the IMU bridges shorter gaps)
  double max_reproj_rms_px = 6.0;  ///< RMS reprojection error after the solve [px]
  double max_velocity_mps = 10.0;  ///< |v_w| [m/s]
  double max_acc_bias = 2.0;       ///< |ba| [m/s^2]
  double max_gyro_bias = 0.5;      ///< |bg| [rad/s]
  double max_jump_m = 1.0;         ///< translation between consecutive frames [m]
  double max_jump_rad = 0.5;       ///< rotation between consecutive frames [rad]
  double max_outlier_ratio = 0.5;  ///< fraction of reprojection residuals above outlier_px
  /// With active IMU factors, a visual failure (too few landmarks, reprojection) is bridged by
  /// the IMU prediction for at most this long [s] when the predicted velocity and biases are
  /// plausible; 0 = re-initialise at once (the behaviour before).
  double max_coast_s = 1.0;
  /// Velocity against image motion (with the IMU): the image speed the state's velocity would
  /// cause, fx * |v lateral to the optical axis| / median landmark depth, may be at most this
  /// many times the measured image speed (FrameTracks::image_speed_px_s, at least
  /// image_speed_floor_px_s; an unmeasured speed counts as the floor). Above, the state is
  /// implausible: a drifting velocity the few visual constraints did not hold. 0 disables.
  double max_image_speed_ratio = 20.0;
  double image_speed_floor_px_s = 50.0;  ///< see max_image_speed_ratio [px/s]

  template <class V>
  void visit(V& v) {
    v("min_tracked_landmarks", min_tracked_landmarks, params::at_least(0));
    v("max_blind_s", max_blind_s, params::positive());
    v("max_blind_imu_s", max_blind_imu_s, params::positive());
    v("max_reproj_rms_px", max_reproj_rms_px, params::positive());
    v("max_velocity_mps", max_velocity_mps, params::positive());
    v("max_acc_bias", max_acc_bias, params::positive());
    v("max_gyro_bias", max_gyro_bias, params::positive());
    v("max_jump_m", max_jump_m, params::positive());
    v("max_jump_rad", max_jump_rad, params::positive());
    v("max_outlier_ratio", max_outlier_ratio, params::in(0.0, 1.0));
    v("max_coast_s", max_coast_s, params::non_negative());
    v("max_image_speed_ratio", max_image_speed_ratio, params::non_negative());
    v("image_speed_floor_px_s", image_speed_floor_px_s, params::positive());
  }
  friend bool operator==(const FailureOptions&, const FailureOptions&) = default;
};

/// What the covariance of a local step (non-keyframe) is (CovarianceOptions::local_step).
enum class LocalCovariance {
  /// Its own marginal, plus the last keyframe's pose covariance (from its window solve) carried
  /// over as a rigid error of the fixed landmarks and frames.
  kComposed,
  /// Its own marginal only: conditioned on the fixed landmarks and frames (far too small as an
  /// absolute pose covariance; docs/backend.md).
  kConditional,
};

/// Covariance of the newest state (FrameResult::covariance; docs/backend.md, "Covariance").
struct CovarianceOptions {
  /// Compute it after the solve that gave the newest pose (cost: docs/backend.md); false: every
  /// covariance is unknown.
  bool enabled = true;
  LocalCovariance local_step = LocalCovariance::kComposed;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    params::choice(
        v, "local_step", local_step,
        {{"composed", LocalCovariance::kComposed}, {"conditional", LocalCovariance::kConditional}});
  }
  friend bool operator==(const CovarianceOptions&, const CovarianceOptions&) = default;
};

/// Zero-velocity update at a standstill (docs/backend.md, "Standstill"). With the IMU, a frame
/// whose tracks the pipeline held because the image was measured still (FrameTracks::held and
/// still_measured: not a hold on an unknown speed, which a surface too faint to measure at
/// cruise also gives) gets a prior v = 0 on its velocity, when the bias-corrected angular rate
/// over the interval is below max_rate_deg_s. The prior keeps the pose from drifting on the IMU
/// through the stop (the estimated velocity there is often off by more than 0.1 m/s) and makes
/// the accelerometer bias observable; a frame that coasts through a stop keeps the previous
/// pose and v = 0.
struct ZuptOptions {
  bool enabled = true;
  /// Velocity noise of the prior [m/s]: about the speed the image-still threshold allows
  /// (pipeline.still_speed_px_s 4 px/s at 1-2 m and f = 300 px: 0.013-0.027 m/s).
  double sigma_mps = 0.02;
  /// The interval's mean angular rate (bias-corrected pre-integration) must be below this
  /// [deg/s] (a rotation moves the image, so a held frame that rotates is not a stop).
  double max_rate_deg_s = 3.0;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("sigma_mps", sigma_mps, params::positive());
    v("max_rate_deg_s", max_rate_deg_s, params::positive());
  }
  friend bool operator==(const ZuptOptions&, const ZuptOptions&) = default;
};

/// Online refinement of the right camera against the left (docs/backend.md, "Stereo
/// calibration"). A principal-point error between the cameras (cx) shifts every disparity by the
/// same amount (2 px at f = 300 px and a 0.12 m baseline is a 10 % depth error at 1.5 m); a focal
/// length error of one camera scales its coordinates (1 % is 1.7 px at the image edge). The
/// window solve estimates both as parameters of every right-camera factor: the right observation
/// is modelled as (1 + s) x the projection + (b, 0) on the right camera's normalized plane. They
/// are kept through the marginalisation, the depth seeds use them, and they survive
/// re-initialisations. The vertical offset is the front end's (frontend.stereo.epipolar_offset).
struct StereoCalibOptions {
  bool enabled = true;
  /// Also without the IMU. The scale s shows without it (a disparity error growing across the
  /// image is no depth scale); the offset b trades off against the metric scale there. Off by
  /// default: on fresh randomised seeds it did not help events-only runs (docs/backend.md,
  /// "Stereo calibration").
  bool without_imu = false;
  /// Estimate b (false: b stays 0). Off by default: with little acceleration to fix the metric
  /// scale b trades off against it and ran to its bound on slow randomised sequences
  /// (docs/backend.md, "Stereo calibration").
  bool offset = false;
  double offset_sigma_px = 2.0;  ///< prior N(0, sigma) on b [px of the right camera]
  double max_offset_px = 8.0;    ///< b is bounded to +-max_offset_px [px]
  bool scale = true;             ///< estimate s (false: s stays 0)
  double scale_sigma = 0.01;     ///< prior N(0, sigma) on s
  double max_scale = 0.04;       ///< s is bounded to +-max_scale

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("without_imu", without_imu);
    v("offset", offset);
    v("offset_sigma_px", offset_sigma_px, params::positive());
    v("max_offset_px", max_offset_px, params::positive());
    v("scale", scale);
    v("scale_sigma", scale_sigma, params::positive());
    v("max_scale", max_scale, params::positive());
  }
  friend bool operator==(const StereoCalibOptions&, const StereoCalibOptions&) = default;
};

/// A smooth-motion prior for stereo-events-only runs (docs/backend.md, "Smooth motion without
/// an IMU"): a vehicle's velocity and turn rate change gradually, so every three consecutive
/// window frames get a factor on the change of their finite-difference velocity and body turn
/// rate, as a random walk of the velocity: over frames dt1 and dt2 apart the change has the
/// standard deviation acc_sigma x sqrt((dt1 + dt2) / 2) (likewise the turn rate). It stands in for
/// the IMU's motion model; with the IMU (backend.use_imu) it is never used.
struct MotionPriorOptions {
  bool enabled = true;
  /// Random walk of the velocity [m/s^2/sqrt(Hz)]: 0.3 lets a vehicle change its speed by
  /// 0.13 m/s (1 sigma) within 0.2 s and 0.3 m/s within a second. Stiffer (0.1) was better on
  /// the survey motion of the randomised benchmark but three times worse on agile motion
  /// (uwe-sim S08); docs/backend.md.
  double acc_sigma = 0.3;
  /// Random walk of the body turn rate [rad/s^2/sqrt(Hz)]: 0.2 is 5 deg/s within 0.2 s.
  double angular_acc_sigma = 0.2;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("acc_sigma", acc_sigma, params::positive());
    v("angular_acc_sigma", angular_acc_sigma, params::positive());
  }
  friend bool operator==(const MotionPriorOptions&, const MotionPriorOptions&) = default;
};

/// Everything the back end reads (configuration section `backend`).
struct BackendOptions {
  bool use_imu = true;  ///< false: stereo events only (constant-velocity/PnP prediction)
  TriangulationOptions triangulation;
  ImuOptions imu;
  SolverOptions solver;
  WindowOptions window;
  InitOptions init;
  FailureOptions failure;
  CovarianceOptions covariance;
  ZuptOptions zupt;
  StereoCalibOptions stereo_calib;
  MotionPriorOptions motion_prior;

  template <class V>
  void visit(V& v) {
    v("use_imu", use_imu);
    v.section("triangulation", triangulation);
    v.section("imu", imu);
    v.section("solver", solver);
    v.section("window", window);
    v.section("init", init);
    v.section("failure", failure);
    v.section("covariance", covariance);
    v.section("zupt", zupt);
    v.section("stereo_calib", stereo_calib);
    v.section("motion_prior", motion_prior);
  }
  friend bool operator==(const BackendOptions&, const BackendOptions&) = default;
};

}  // namespace aquaev::backend
