#pragma once
/// \file The sliding-window stereo(-inertial) estimator: FrameTracks (+ IMU) in, pose out.
///
/// World frame: with an IMU, gravity is along -z of the world and the world origin is the first
/// body position of the (first) initialisation, yaw that of the first body frame (the minimal
/// rotation that aligns the estimated gravity with -z). Without an IMU the world is the first
/// body frame. After a failure the estimator re-initialises from the last good pose, so the
/// trajectory continues in the same world frame. See docs/backend.md.

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/backend/factors.hpp"
#include "aquaev/backend/options.hpp"
#include "aquaev/backend/preintegration.hpp"
#include "aquaev/core/camera.hpp"
#include "aquaev/core/frame_tracks.hpp"
#include "aquaev/core/types.hpp"

namespace aquaev::backend {

/// What the estimator is doing.
enum class TrackingState {
  kInitializing,  ///< waiting for enough stereo depth, or aligning with the IMU
  kTracking,      ///< pose is estimated
  kLost,          ///< a failure was detected at this frame; the estimator was reset
};

/// Short name of a state ("initializing", "tracking", "lost").
const char* to_string(TrackingState s);

/// Per-frame output of Estimator::add_frame.
struct FrameResult {
  TimeNs t_ns = 0;
  TrackingState state = TrackingState::kInitializing;
  bool pose_valid = false;  ///< true when T_w_b is an estimate for this frame
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();
  int features = 0;      ///< features in the frame
  int stereo = 0;        ///< features with a right match
  int triangulated = 0;  ///< features whose landmark has a depth
  /// Of those, the landmarks anchored in an earlier frame: only they constrain this frame's pose
  /// (a landmark seeded here does not). After a blind stretch the failure check counts these.
  int tracked_landmarks = 0;
  int new_depths = 0;           ///< landmarks that received a depth at this frame
  double median_depth_m = 0.0;  ///< of the landmarks seen in the frame (left camera; 0 = none)
  int landmarks_in_solve = 0;
  bool keyframe = false;
  double solve_ms = 0.0;
  int solver_iterations = 0;
  double reproj_rms_px = 0.0;
  bool escalated = false;   ///< the local step was redone as a full window solve
  bool stationary = false;  ///< a standstill: zero-velocity prior on this frame (ZuptOptions)
  /// The right camera's estimated correction (StereoCalibOptions): its observations sit
  /// stereo_offset_px right of, and (1 + stereo_scale) times as far from the centre as, where the
  /// calibration projects them.
  double stereo_offset_px = 0.0;
  double stereo_scale = 0.0;
  /// A visual failure was bridged by the IMU: the pose is the IMU prediction (state tracking).
  bool coasting = false;
  int reinitialisations = 0;  ///< total so far
  std::string failure;        ///< reason when state == kLost (or what was coasted over)
  /// Covariance of this frame's state from the solve that produced it, conditioned on what that
  /// solve held fixed, so optimistic (docs/backend.md, "Covariance"). Order [dp_w (m), dθ_w
  /// (rad), dv_w (m/s), db_a, db_g]: position in the world frame, rotation about the world axes
  /// (R_true = Exp(dθ_w) R_w_b), as nav_msgs/Odometry's pose covariance. Only the upper-left
  /// covariance_dim x covariance_dim block holds values: 0 = unknown (no solve gave this pose:
  /// the first frame of a start, coasting, lost, covariance.enabled false), 6 = the pose,
  /// 15 = the pose, velocity and biases (IMU factors active).
  int covariance_dim = 0;
  Eigen::Matrix<double, 15, 15> covariance = Eigen::Matrix<double, 15, 15>::Zero();
  double covariance_ms = 0.0;  ///< time spent computing it [ms]
  /// sqrt(trace) of the position covariance [m]: the RMS position error it predicts; NaN when
  /// unknown.
  [[nodiscard]] double position_sigma_m() const;
  /// sqrt(trace) of the rotation covariance [deg]; NaN when unknown.
  [[nodiscard]] double rotation_sigma_deg() const;
};

/// Cumulative counters.
struct EstimatorStats {
  int frames = 0;
  int keyframes = 0;
  int marginalisations = 0;
  int dropped_frames = 0;       ///< non-keyframes removed from the window
  int restarted_landmarks = 0;  ///< landmarks restarted after their anchor was marginalised
  int reinitialisations = 0;
  int failures_few_tracks = 0;
  int failures_reprojection = 0;
  int failures_jump = 0;
  int failures_velocity_bias = 0;
  int escalations = 0;     ///< local steps redone as full solves
  int coasted_frames = 0;  ///< frames whose visual failure the IMU bridged
  int imu_alignments = 0;
  int imu_alignment_rejections = 0;
  double total_solve_ms = 0.0;
};

/// A landmark for map export.
struct MapPoint {
  std::uint64_t id = 0;
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();
  int observations = 0;
};

/// Sliding-window optimisation over keyframes with stereo reprojection factors, optional IMU
/// pre-integration factors and a marginalisation prior. Deterministic for the same input when
/// solver.num_threads == 1 and the time budget is not reached.
class Estimator {
 public:
  Estimator(StereoRig rig, BackendOptions options);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  /// Processes one frame. `imu_since_last_frame`: samples (IMU clock) after the previous call's
  /// samples, up to at least this frame's time if possible; ignored when use_imu is false.
  FrameResult add_frame(const FrameTracks& frame,
                        const std::vector<ImuSample>& imu_since_last_frame);

  /// Landmarks: those that left the window (archived with their last estimate) and the current.
  [[nodiscard]] std::vector<MapPoint> map_points() const;
  /// Moves the archived landmarks (those that left the window) out; map_points() then holds only
  /// the ones archived since and the current. Lets a caller bound or stream the map.
  [[nodiscard]] std::vector<MapPoint> take_archived_points();
  [[nodiscard]] const EstimatorStats& stats() const { return stats_; }
  [[nodiscard]] TrackingState state() const { return state_; }
  [[nodiscard]] const BackendOptions& options() const { return opt_; }
  /// Window size now (frames).
  [[nodiscard]] int window_frames() const { return static_cast<int>(window_.size()); }

 private:
  struct Frame;
  struct Landmark;
  /// A body state at one time.
  struct State {
    TimeNs t_ns = 0;
    Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
    Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< world velocity (stereo only: of the poses)
    Eigen::Vector3d ba = Eigen::Vector3d::Zero(), bg = Eigen::Vector3d::Zero();
  };
  /// Where the next initialisation starts (after a failure).
  struct Restart {
    bool valid = false;
    State state;
    bool keep_alignment = false;  ///< the IMU state is consistent: restart aligned
  };
  /// What check_failure found.
  enum class FailureKind {
    kNone,
    kFewLandmarks,  ///< vision says too little: the IMU may bridge it
    kReprojection,  ///< vision disagrees with the state: either may be wrong
    kState,         ///< the state itself is implausible (jump, velocity, biases)
  };
  struct Failure {
    FailureKind kind = FailureKind::kNone;
    std::string reason;
  };

  void append_imu(const std::vector<ImuSample>& imu);
  std::unique_ptr<Preintegration> integrate_to(TimeNs t_cam_ns, const Frame* prev) const;
  void trim_imu(TimeNs t_imu_ns);
  bool try_start(std::unique_ptr<Frame> f, FrameResult& res);
  void predict(Frame& f) const;
  void refine_with_pnp(Frame& f) const;
  /// PnP RANSAC of f's observations of landmarks anchored in earlier frames (guess: start).
  [[nodiscard]] std::optional<Eigen::Isometry3d> visual_pose(const Frame& f,
                                                             const Eigen::Isometry3d& guess,
                                                             int* inliers = nullptr,
                                                             int* candidates = nullptr) const;
  void add_observations(Frame& f);
  bool decide_keyframe(const Frame& f) const;
  int seed_depths();
  void repropagate_if_needed();
  /// Full window solve, or (motion_only) the newest frame's state against fixed landmarks. The
  /// problem is kept in last_solve_ until newest_covariance() has used it.
  void solve(FrameResult& res, bool motion_only);
  struct SolveProblem;
  /// Covariance of the newest state from last_solve_ into res (estimator_covariance.cpp); frees
  /// last_solve_.
  void newest_covariance(FrameResult& res);
  /// Applies window.outlier_policy to the residuals above window.outlier_px of a full solve;
  /// returns how many observations or depths were removed.
  int remove_outliers(const std::vector<std::pair<std::uint64_t, std::uint64_t>>& outliers);
  /// After a local step: drops the newest frame's observations that were outliers (kLandmark
  /// policy: their depths); returns how many.
  /// What is left of backend.solver.max_solve_time_s for this frame's solves [s].
  [[nodiscard]] double solve_budget_left_s(const FrameResult& res) const;
  int remove_newest_outliers();
  /// The newest frame's state: a local step, escalated to a full solve when it leaves many
  /// outliers (solver.escalate_*), then outlier removal.
  void estimate_newest(FrameResult& res, bool full);
  bool align_imu();
  Failure check_failure(const FrameResult& res, const Frame& prev, const Frame& cur);
  struct VisualFactor;
  /// The landmark's factors in the window; with only_pose, only those whose blocks include it
  /// (the local step's), in the same order.
  void visual_factors(Landmark& l, std::vector<VisualFactor>& out,
                      const double* only_pose = nullptr) const;
  [[nodiscard]] std::unique_ptr<ceres::LossFunction> make_loss() const;
  /// One gauge factor and the parameter blocks it touches.
  struct GaugeFactor {
    std::unique_ptr<ceres::CostFunction> cost;
    std::vector<double*> blocks;
  };
  /// The gauge on frame f (the oldest window frame until a marginalisation prior exists): stereo
  /// only, its whole pose; with the IMU active, its position and yaw (roll and pitch follow
  /// gravity) and the bias prior.
  [[nodiscard]] std::vector<GaugeFactor> make_gauge(Frame& f) const;
  /// The smooth-motion factor of three consecutive window frames (MotionPriorOptions); none with
  /// the IMU, when disabled, or for frames not in time order.
  [[nodiscard]] std::unique_ptr<ceres::CostFunction> smooth_motion(const Frame& a, const Frame& b,
                                                                   const Frame& c) const;
  void remove_unobserved();
  void marginalize_oldest();
  void drop_frame(std::size_t index);
  void reanchor_or_remove(std::uint64_t removed_frame_id, std::size_t removed_index);
  void reset_after_failure(const Failure& failure);
  [[nodiscard]] bool landmark_usable(const Landmark& l) const;
  /// Observations in the window of each landmark, in the order of landmarks_ (a right match
  /// counts twice, as in landmark_usable): one merge per frame instead of one lookup per
  /// landmark and frame.
  [[nodiscard]] std::vector<int> observation_counts() const;
  /// landmark_usable with the landmark's count from observation_counts().
  [[nodiscard]] bool landmark_usable(const Landmark& l, int observations) const;
  [[nodiscard]] Eigen::Vector3d landmark_world(const Landmark& l) const;
  [[nodiscard]] const Frame* frame_by_id(std::uint64_t id) const;
  [[nodiscard]] std::size_t index_of(std::uint64_t id) const;
  [[nodiscard]] Eigen::Vector3d gravity() const;
  void fill_result(const Frame& f, FrameResult& res) const;
  /// Pose of the first frame: roll and pitch from the accelerometer (identity without an IMU).
  [[nodiscard]] Eigen::Isometry3d levelled_start(TimeNs t_cam_ns) const;
  /// Whether this frame's pose goes out (tracking, or visual-only before the IMU alignment).
  [[nodiscard]] bool pose_reportable() const;

  Frame& push_frame(std::unique_ptr<Frame> f);
  /// Whether the newest (held) frame is a stop for the zero-velocity prior (ZuptOptions).
  [[nodiscard]] bool at_standstill(const Frame& cur) const;
  FrameResult finish_frame(Frame& cur, FrameResult& res);
  void remember_good(const Frame& f);
  /// The first frame's state: levelled at the start, else the restart state carried to t_ns (IMU
  /// propagation when aligned, else constant velocity for init.max_extrapolation_s).
  [[nodiscard]] State start_state(TimeNs t_ns) const;
  [[nodiscard]] State propagate(const State& s, const Preintegration& pre) const;
  /// Image speed [px/s] the newest state's velocity would cause (0 when not checked: no IMU, no
  /// depth, or failure.max_image_speed_ratio 0).
  [[nodiscard]] double velocity_image_speed(const Frame& cur, const FrameResult& res) const;
  /// Whether the right-camera factors carry the correction block, and whether a full solve
  /// estimates it (StereoCalibOptions).
  [[nodiscard]] bool correction_used() const;
  [[nodiscard]] bool correction_estimated() const;
  /// Whether visual_factors() gives the right-camera factors the correction block.
  [[nodiscard]] bool correction_in_factors() const;
  /// The right camera's correction (b on its normalized plane, s); zero when not used.
  [[nodiscard]] Eigen::Vector2d right_correction() const;
  [[nodiscard]] bool plausible(const Eigen::Vector3d& v, const Eigen::Vector3d& ba,
                               const Eigen::Vector3d& bg) const;
  /// With active IMU factors a visual failure is bridged by the IMU for failure.max_coast_s when
  /// the predicted state is plausible.
  bool can_coast(const Failure& failure, const Frame& cur);
  /// The newest frame takes the IMU prediction; landmarks that disagree with it are split.
  void coast(Frame& cur, FrameResult& res, const std::string& reason);

  StereoRig rig_;
  BackendOptions opt_;
  TrackingState state_ = TrackingState::kInitializing;
  bool imu_active_ = false;  ///< IMU factors are used (after alignment)
  std::deque<std::unique_ptr<Frame>> window_;
  std::map<std::uint64_t, Landmark> landmarks_;
  std::shared_ptr<MarginalPrior> prior_;
  bool have_gauge_ = false;
  Eigen::Matrix<double, 7, 1> gauge_pose_;
  Eigen::Vector3d gauge_ba_ = Eigen::Vector3d::Zero(), gauge_bg_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gauge_v_ = Eigen::Vector3d::Zero();  ///< velocity prior mean (levelled start)
  std::vector<ImuSample> imu_;  ///< samples from just before the newest frame on
  Restart restart_;
  bool ever_aligned_ = false;
  TimeNs prev_frame_ns_ = 0;            ///< time of the last measured frame (blind-stretch check)
  bool newest_still_measured_ = false;  ///< the newest frame is held, its hold on a measured stop
  double newest_rate_deg_s_ = 0.0;      ///< mean bias-corrected angular rate of the newest interval
  bool newest_held_ = false;  ///< the newest frame repeats held tracks (FrameTracks::held)
  double newest_image_speed_px_s_ = -1.0;  ///< FrameTracks::image_speed_px_s of the newest frame
  State last_good_;                        ///< the last frame whose pose went out
  bool have_last_good_ = false;
  Eigen::Vector3d visual_velocity_ = Eigen::Vector3d::Zero();  ///< stereo only, of the poses
  State predicted_;             ///< the newest frame's prediction (IMU or constant velocity)
  TimeNs coast_since_ns_ = -1;  ///< first coasted frame of the current stretch (-1: none)
  std::optional<State> visual_restart_;  ///< set by can_coast when PnP overrules the state
  double outlier_ratio_ = 0.0;
  /// Residuals above window.outlier_px of the last solve, (landmark, frame).
  std::vector<std::pair<std::uint64_t, std::uint64_t>> pending_outliers_;
  double frame_outlier_ratio_ = 0.0;  ///< of the newest frame's first (or escalated) solve
  std::uint64_t next_frame_id_ = 0;
  std::vector<MapPoint> archive_;
  std::unique_ptr<SolveProblem> last_solve_;  ///< the last solve's problem (covariance)
  /// The right camera's correction block (b, s) (StereoCalibOptions). On the heap: the
  /// marginalisation prior refers to it by address. Survives re-initialisations.
  std::unique_ptr<std::array<double, 2>> right_correction_ =
      std::make_unique<std::array<double, 2>>();
  /// The pose covariance (world convention) a keyframe's window solve gave it: the error of the
  /// structure a later local step holds fixed (covariance.local_step composed).
  struct CovarianceAnchor {
    std::uint64_t frame_id = 0;
    Eigen::Matrix<double, 6, 6> pose = Eigen::Matrix<double, 6, 6>::Zero();
  };
  std::optional<CovarianceAnchor> covariance_anchor_;
  EstimatorStats stats_;
};

}  // namespace aquaev::backend
