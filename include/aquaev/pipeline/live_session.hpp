#pragma once
/// \file A whole live run without ROS: configuration and calibration as `aquaev run` loads them,
/// arriving messages -> LiveInput (the offline decoders and Packetizer) -> LiveQueue (overload
/// policy) -> Odometry, with the lag and event-to-pose latency of every frame, and the run's files
/// (RunRecorder) at the end. The ROS node (ros/) only moves bytes in and messages out.
///
/// This header is C++17 on purpose and includes no other AquaEV header: Debian's ROS1 message
/// headers do not compile as C++20 (std::allocator<void>::rebind), so the node is built as C++17
/// and sees the pipeline only through these plain types.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace aquaev::pipeline {

/// What a live run is told (the node's parameters; see docs/ros.md).
struct LiveSettings {
  std::string config;  ///< YAML configuration file ("" = built-in defaults)
  std::string calib;   ///< Kalibr folder or camchain file
  std::string out;     ///< output folder ("" = no files)
  std::string gt;      ///< ground truth for the ATE in summary.json ("" = none)
  /// Override the configuration's input.*_topic when not empty; right_topic "none" = monocular.
  std::string left_topic, right_topic, imu_topic;
  bool no_imu = false;  ///< stereo events only
  bool serial = false;  ///< reproducible mode (not real time)
};

/// What the run subscribes to and the rig's fixed transforms.
struct LiveSetup {
  bool has_right = false, has_imu = false;
  std::string left_topic, right_topic, imu_topic;
  Eigen::Isometry3d T_b_cl = Eigen::Isometry3d::Identity();  ///< cam0 in the body
  Eigen::Isometry3d T_b_cr = Eigen::Isometry3d::Identity();  ///< cam1 in the body
  int width = 0, height = 0;                                 ///< left sensor size
};

/// The input streams (mirrors io::StreamRole).
enum class LiveRole { kLeft = 0, kRight = 1, kImu = 2 };

/// The estimator's state (mirrors backend::TrackingState).
enum class LiveState { kInitializing, kTracking, kLost };

/// One processed frame, as the node publishes it.
struct LiveFrame {
  std::int64_t t_ns = 0;  ///< the packet's reference time (data clock)
  bool tracked = false;   ///< went through the front and back end
  bool has_pose = false;  ///< T_w_b is an estimate (tracked and valid)
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
  bool has_velocity = false;                      ///< v_b is estimated (with the IMU)
  Eigen::Vector3d v_b = Eigen::Vector3d::Zero();  ///< body velocity in the body frame [m/s]
  bool has_rate = false;                          ///< omega_b from the packet's last gyro sample
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();  ///< gyro minus estimated bias [rad/s]
  /// Covariance of [x, y, z, rotation about the world's x, y, z] (nav_msgs/Odometry's order):
  /// position and rotation in the world frame, from the estimator (backend::FrameResult).
  bool has_pose_covariance = false;
  Eigen::Matrix<double, 6, 6> pose_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  /// Covariance of [v_b, omega_b] (body frame) with the IMU: the velocity's from the estimator,
  /// the rate's = that of the gyro bias + one gyro sample's white noise.
  bool has_twist_covariance = false;
  Eigen::Matrix<double, 6, 6> twist_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  LiveState state = LiveState::kInitializing;
  std::string state_name, tau_stage;
  double tau_ms = 0.0, metric = 0.0;
  int features = 0, stereo_matches = 0, tracked_landmarks = 0;
  double lag_ms = 0.0;  ///< arrival of the packet's last event -> start of its processing
  int merged = 1;       ///< input packets in this frame (> 1: the pipeline was behind)
  std::uint64_t reduced_events = 0;
};

/// A landmark of the map for publishing.
struct LiveMapPoint {
  float x = 0, y = 0, z = 0;  ///< world frame [m]
  std::uint32_t observations = 0;
};

/// A live run. on_message() is called from one thread (the subscriptions'), next() / frame_done()
/// and the views from another (processing); both on the steady clock's nanoseconds.
class LiveSession {
 public:
  /// Loads the configuration and calibration; throws InputError (or ConfigError) when one is bad.
  explicit LiveSession(const LiveSettings& settings);
  ~LiveSession();
  LiveSession(const LiveSession&) = delete;
  LiveSession& operator=(const LiveSession&) = delete;

  [[nodiscard]] const LiveSetup& setup() const;

  /// One serialised message; throws InputError for a type the reader does not decode or bytes
  /// that do not decode.
  void on_message(LiveRole role, const std::string& type, const std::string& md5,
                  const std::uint8_t* data, std::size_t size, std::int64_t arrival_ns);
  /// The input has ended (call once no on_message can run any more): cuts the packets still held.
  void finish_input(std::int64_t now_ns);

  /// Takes the next frame from the queue (waiting up to timeout_ms) and processes it; false on a
  /// timeout or when the input has ended and everything was processed (then done()).
  bool next(int timeout_ms, LiveFrame& frame);
  /// After next(): the frame's pose was published at publish_ns (latency = publish_ns - arrival
  /// of its last event), or 0 when it had none; writes its diagnostics.csv row.
  void frame_done(std::int64_t publish_ns);
  [[nodiscard]] bool done() const;

  /// Views of the last processed frame (processing thread only).
  [[nodiscard]] const cv::Mat& time_surface_left() const;
  [[nodiscard]] const cv::Mat& time_surface_right() const;
  /// Left | right surface with the last tracked frame's features and stereo matches (BGR).
  [[nodiscard]] cv::Mat track_image(const LiveFrame& frame) const;
  [[nodiscard]] std::vector<LiveMapPoint> map_points() const;
  /// The state, tau, M(tau), queue lag, latency (of the frame just done: call after frame_done())
  /// and the event / packet counts as key/values.
  [[nodiscard]] std::vector<std::pair<std::string, std::string>> diagnostics(
      const LiveFrame& frame) const;

  /// A streams problem a person should hear about, or "": a subscribed right-camera or IMU topic
  /// that has carried nothing while the left one has (every packet then waits for
  /// live.max_lookahead_ms of data: a wrong topic name, or ~no_imu / ~right_topic none missing).
  [[nodiscard]] std::string input_warning() const;

  /// Writes the run's files (with ~out) and returns the live figures of summary.json as JSON
  /// text (also without ~out). Call once, after done().
  std::string finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aquaev::pipeline
