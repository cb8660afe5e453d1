#pragma once
/// \file A small synthetic stereo scene for the front end's tests and benchmarks: a textured plane
/// seen by a calibrated stereo rig in smooth motion, rendered as time-surface-like images with
/// exact ground truth (depth, disparity, temporal flow). Not part of aquaev_frontend: it is the
/// separate target aquaev::frontend_synthetic, a fixture until the shared simulator replaces it.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/frame_tracks.hpp"
#include "aquaev/frontend/frontend.hpp"

namespace aquaev::frontend::synthetic {

/// Plane texture: blobs repeated with a period along the baseline (x) or not repeated at all.
enum class Texture { kPeriodic, kRandom };

/// Scene, rig and motion. World frame = left camera frame at t = 0 (z forward, x right, y down).
struct SceneOptions {
  int width = 346, height = 260;
  double focal_px = 250.0;
  std::vector<double> distortion;  ///< radtan {k1, k2, p1, p2} for both cameras ({} = none)
  double baseline_m = 0.2;         ///< right camera at +baseline along x of the left one
  double depth_m = 1.0;            ///< plane distance along the optical axis at t = 0
  double tilt_rad = 0.15;          ///< plane tilt about the x axis (depth varies with v)
  Texture texture = Texture::kPeriodic;
  double period_m = 0.08;        ///< texture period along x (periodic texture)
  double blob_radius_m = 0.012;  ///< mean blob radius
  double texel_m = 0.0025;
  Eigen::Vector3d velocity_mps{0.30, 0.15, 0.0};  ///< constant rig velocity in the world
  Eigen::Vector3d omega_rps{0.0, 0.0, 0.05};      ///< constant angular velocity (left camera)
  double tau_s = 0.015;                           ///< time-surface decay
  double window_tau = 3.0;        ///< edge maps rendered back to t - window_tau * tau
  double max_step_px = 0.7;       ///< image motion between two rendered sub-poses
  double edge_saturation = 0.08;  ///< gradient magnitude (intensity per px) mapped to 1
  std::uint32_t seed = 7;
};

/// The scene. All times are seconds from the start (t >= 0).
class Scene {
 public:
  explicit Scene(const SceneOptions& options);

  [[nodiscard]] const StereoRig& rig() const { return rig_; }
  [[nodiscard]] const SceneOptions& options() const { return opt_; }
  /// Left-camera pose in the world at t.
  [[nodiscard]] Eigen::Isometry3d T_w_cl(double t) const;
  /// Time-surface-like 8-bit image of the left (right = false) or right camera at t.
  [[nodiscard]] cv::Mat render_ts(bool right, double t) const;
  /// Intensity image in [0, 1] (CV_32F) at t.
  [[nodiscard]] cv::Mat render_intensity(bool right, double t) const;
  /// World point on the plane seen at a (distorted) pixel, if the ray hits the plane in front.
  [[nodiscard]] std::optional<Eigen::Vector3d> point_at(bool right, double t,
                                                        const Eigen::Vector2d& uv) const;
  /// Pixel of a world point at t (nullopt behind the camera or outside the image).
  [[nodiscard]] std::optional<Eigen::Vector2d> project(bool right, double t,
                                                       const Eigen::Vector3d& p_w) const;
  /// Ground-truth right pixel of a left pixel at t.
  [[nodiscard]] std::optional<Eigen::Vector2d> right_of(double t,
                                                        const Eigen::Vector2d& uv_l) const;
  /// Ground-truth position at t_b of the scene point seen at uv_a (left camera) at t_a.
  [[nodiscard]] std::optional<Eigen::Vector2d> flow_left(double t_a, const Eigen::Vector2d& uv_a,
                                                         double t_b) const;
  /// Typical image speed of the scene [px/s] (for choosing sub-steps).
  [[nodiscard]] double image_speed_px() const;

 private:
  [[nodiscard]] Eigen::Isometry3d T_w_c(bool right, double t) const;
  void build_texture();

  SceneOptions opt_;
  StereoRig rig_;
  Eigen::Vector3d n_w_, o_w_, e1_w_, e2_w_;  ///< plane normal, origin and in-plane axes
  cv::Mat texture_;                          ///< CV_32F in [0, 1]
  cv::Mat rays_[2];                          ///< CV_32FC2 undistorted normalized coords per pixel
};

/// A named scenario for tests and benchmarks.
struct Scenario {
  std::string name;
  SceneOptions scene;
  double rate_hz = 30.0;         ///< stereo frames per second
  int frames = 8;                ///< frames processed (the last one is evaluated)
  double initial_depth_m = 1.1;  ///< the matcher's seed (deliberately not the true depth)
};

/// Rendered left/right time surfaces of consecutive frames.
struct Sequence {
  std::vector<double> t;  ///< frame times [s]
  std::vector<cv::Mat> left, right;
};

/// Renders `frames` stereo frames at `rate_hz`, starting at t0.
Sequence render_sequence(const Scene& scene, double rate_hz, int frames, double t0 = 0.1);

/// Stereo matches of one frame scored against the scene's ground truth.
struct StereoScore {
  int features = 0;  ///< left features in the frame
  int matched = 0;   ///< with a right pixel
  int correct = 0;   ///< right pixel within tol_px of the true one
  [[nodiscard]] double precision() const { return matched > 0 ? double(correct) / matched : 0.0; }
};

/// Scores the stereo matches of `tracks` (frame at time t) within tol_px.
StereoScore score_stereo(const Scene& scene, double t, const FrameTracks& tracks,
                         double tol_px = 1.0);

/// What a front end did on a whole sequence.
struct SequenceRun {
  StereoScore last;  ///< score of the last frame
  FrameTracks last_tracks;
  std::vector<FrameTracks> tracks;   ///< every frame
  std::vector<FrontendStats> stats;  ///< every frame
};

/// Runs a Frontend built from `options` on the sequence and scores the last frame.
SequenceRun run_sequence(const Scene& scene, const Sequence& seq, const FrontendOptions& options);

/// The three built-in scenarios: wide baseline + periodic texture, wider baseline + finer
/// period + faster motion, and random texture at a moderate baseline.
std::vector<Scenario> builtin_scenarios();

}  // namespace aquaev::frontend::synthetic
