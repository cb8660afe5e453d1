#pragma once
/// \file Plain data that crosses module boundaries. See docs/conventions.md for the notation.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace aquaev {

/// Time in integer nanoseconds (never double seconds at epoch scale).
using TimeNs = std::int64_t;

/// One change-detection event. Fields are ordered for a 16-byte layout.
struct Event {
  TimeNs t_ns = 0;        ///< timestamp [ns]
  std::uint16_t x = 0;    ///< column [px], 0 = left
  std::uint16_t y = 0;    ///< row [px], 0 = top
  bool polarity = false;  ///< true = ON (brightness increase), false = OFF
  friend bool operator==(const Event&, const Event&) = default;
};
static_assert(sizeof(Event) == 16, "Event is expected to be 16 bytes");

/// Events of one camera, ordered by time (readers guarantee the order).
using EventArray = std::vector<Event>;

/// One IMU reading in the IMU (body) frame b.
struct ImuSample {
  TimeNs t_ns = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();   ///< specific force [m/s^2]
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();  ///< angular rate [rad/s]
  friend bool operator==(const ImuSample&, const ImuSample&) = default;
};

/// A pose T_w_b (body in world) at one time: p_w = q_w_b * p_b + p_w_b.
struct PoseStamped {
  TimeNs t_ns = 0;
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();

  /// The pose as an isometry T_w_b.
  [[nodiscard]] Eigen::Isometry3d T_w_b() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q_w_b.normalized().toRotationMatrix();
    T.translation() = p_w_b;
    return T;
  }
  friend bool operator==(const PoseStamped& a, const PoseStamped& b) {
    return a.t_ns == b.t_ns && a.p_w_b == b.p_w_b && a.q_w_b.coeffs() == b.q_w_b.coeffs();
  }
};

/// Everything that arrived for one processing step ending at t_ref_ns.
/// Left/right events lie in (previous t_ref, t_ref]; imu holds the samples up to t_ref;
/// ground_truth holds the poses that fell in the same interval (empty when the input has none).
struct StereoEventPacket {
  TimeNs t_ref_ns = 0;
  EventArray left;
  EventArray right;
  std::vector<ImuSample> imu;
  std::vector<PoseStamped> ground_truth;
  friend bool operator==(const StereoEventPacket&, const StereoEventPacket&) = default;
};

}  // namespace aquaev
