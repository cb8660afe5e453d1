#pragma once
/// \file The underwater stereo event simulator: a scenario in, StereoEventPacket's and exact ground
/// truth out (in memory; see sim/dataset_writer.hpp for files). Deterministic for a given scenario
/// and seed, whatever the number of threads.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/types.hpp"
#include "aquaev/sim/event_camera.hpp"
#include "aquaev/sim/floor.hpp"
#include "aquaev/sim/random.hpp"
#include "aquaev/sim/renderer.hpp"
#include "aquaev/sim/scenario.hpp"
#include "aquaev/sim/trajectory.hpp"

namespace aquaev::sim {

/// Camera index: 0 = left (cl), 1 = right (cr).
enum CameraId : int { kLeft = 0, kRight = 1 };

/// The noise-free IMU reading of a body state: specific force R_w_b^T (a_w - g_w) and the body
/// angular rate (g_w = (0, 0, -gravity)).
ImuSample ideal_imu(const BodyState& s, double gravity, TimeNs t_ns);

/// The rig a scenario describes (cameras, extrinsics, IMU noise, topics).
StereoRig make_rig(const Scenario& scenario);

/// A copy of the scenario with every noise source off: no threshold mismatch, background activity,
/// hot pixels, IMU noise or IMU bias. Caustics stay as they are (they are signal).
Scenario without_noise(Scenario scenario);

/// True IMU biases at one sample.
struct ImuBias {
  TimeNs t_ns = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
};

/// Counters of a run so far.
struct SimStats {
  std::uint64_t packets = 0;
  std::uint64_t renders = 0;  ///< render instants (each renders both cameras)
  std::array<std::uint64_t, 2> events{0, 0};
  std::uint64_t imu_samples = 0;
  std::uint64_t poses = 0;
};

/// Generates a scenario's data packet by packet (60 Hz by default).
class Simulator {
 public:
  explicit Simulator(Scenario scenario);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  [[nodiscard]] const Scenario& scenario() const { return scenario_; }
  [[nodiscard]] const StereoRig& rig() const { return rig_; }
  [[nodiscard]] const CameraModel& camera(int cam) const {
    return cam == kLeft ? *rig_.left : *rig_.right;
  }
  [[nodiscard]] const FloorScene& scene() const { return *scene_; }
  [[nodiscard]] const Trajectory& trajectory() const { return trajectory_; }
  [[nodiscard]] TimeNs start_ns() const { return start_ns_; }
  [[nodiscard]] TimeNs end_ns() const { return packet_time(n_packets_); }
  [[nodiscard]] std::int64_t packet_count() const { return n_packets_; }
  /// End stamp of packet k (k = 0 is the start).
  [[nodiscard]] TimeNs packet_time(std::int64_t k) const;

  /// Body state and pose T_w_b at time t.
  [[nodiscard]] BodyState state_at(TimeNs t) const;
  [[nodiscard]] PoseStamped pose_at(TimeNs t) const;
  /// Pose T_w_c of a camera at time t.
  [[nodiscard]] Eigen::Isometry3d T_w_c(int cam, TimeNs t) const;
  /// World point of the floor seen by pixel uv of a camera at time t (nullopt if none).
  [[nodiscard]] std::optional<Eigen::Vector3d> floor_point(int cam, TimeNs t,
                                                           const Eigen::Vector2d& uv) const;
  /// Camera-frame depth z of that floor point (ground-truth depth).
  [[nodiscard]] std::optional<double> depth_at(int cam, TimeNs t, const Eigen::Vector2d& uv) const;
  /// Clean log radiance of a camera (row-major width x height) at time t; depth optional.
  void render_log_intensity(int cam, TimeNs t, std::vector<float>& out,
                            std::vector<float>* depth = nullptr) const;
  /// An 8-bit grey image (gamma 1/2.2, scaled by the light level) of a camera at time t.
  [[nodiscard]] std::vector<std::uint8_t> render_image(int cam, TimeNs t) const;

  /// The next packet (events of both cameras in (previous end, end], IMU and ground truth in the
  /// same interval; the first also holds the samples at the start), or nullopt at the end.
  std::optional<StereoEventPacket> next_packet();
  [[nodiscard]] bool done() const { return k_next_ > n_packets_; }
  [[nodiscard]] const SimStats& stats() const { return stats_; }
  /// True IMU biases of every sample produced so far (none after record_imu_biases(false)).
  [[nodiscard]] const std::vector<ImuBias>& imu_biases() const { return biases_; }
  /// Whether imu_biases() keeps every sample's biases (default on); off for streams of unbounded
  /// duration (`aquaev bench soak`), whose memory would otherwise grow with it.
  void record_imu_biases(bool on) { record_biases_ = on; }
  /// The event-camera state (thresholds, references) of a camera.
  [[nodiscard]] const EventCamera& event_camera(int cam) const { return *event_cams_[cam]; }

 private:
  [[nodiscard]] double seconds(TimeNs t) const { return static_cast<double>(t - start_ns_) * 1e-9; }
  [[nodiscard]] TimeNs render_interval(TimeNs t) const;
  void simulate_camera(int cam, const std::vector<TimeNs>& renders, TimeNs t0, TimeNs t1,
                       EventArray& out);
  ImuSample next_imu_sample();

  Scenario scenario_;
  StereoRig rig_;
  std::array<Eigen::Isometry3d, 2> T_b_c_;
  std::unique_ptr<FloorScene> scene_;
  Trajectory trajectory_;
  std::array<std::unique_ptr<CameraRenderer>, 2> renderers_;
  std::array<std::unique_ptr<EventCamera>, 2> event_cams_;
  std::array<std::vector<float>, 2> buffers_;
  TimeNs start_ns_ = 0;
  std::int64_t n_packets_ = 0;
  std::int64_t k_next_ = 0;
  // IMU state
  Rng imu_rng_;
  std::int64_t imu_k_ = 0;
  Eigen::Vector3d bias_acc_, bias_gyro_;
  std::vector<ImuBias> biases_;
  bool record_biases_ = true;
  std::int64_t gt_k_ = 0;
  SimStats stats_;
};

}  // namespace aquaev::sim
