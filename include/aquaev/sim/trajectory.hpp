#pragma once
/// \file Smooth analytic robot trajectories (C-infinity: sums of sinusoids and a smooth time warp),
/// so that velocities, accelerations and angular rates are exact and the IMU has no model error.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/sim/scenario.hpp"

namespace aquaev::sim {

/// Kinematic state of the body frame b in the world frame w (z up, floor at z = 0).
struct BodyState {
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();  ///< position [m]
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();  ///< velocity [m/s]
  Eigen::Vector3d a_w = Eigen::Vector3d::Zero();  ///< acceleration [m/s^2]
  Eigen::Matrix3d R_w_b = Eigen::Matrix3d::Identity();
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();  ///< angular rate in the body frame [rad/s]
};

/// A sum of sinusoids a*sin(w*x + phi) with analytic derivatives.
struct SineSum {
  struct Term {
    double a = 0, w = 0, phi = 0;
  };
  double offset = 0;
  std::vector<Term> terms;
  /// Value and first two derivatives at x.
  [[nodiscard]] std::array<double, 3> eval(double x) const;
};

/// A full stop: the robot stands exactly still in [t_stop, t_go] [s]; it decelerates over the
/// ramp before t_stop and accelerates over the ramp after t_go.
struct Stop {
  double t_stop = 0.0, t_go = 0.0;
};

/// p(t) = P(kappa * w(m(t))) with w(m) = m + (beta/nu) sin(nu m + phi) (speed varies, beta = 1
/// stops), attitude R = Rz(yaw) Ry(pitch) Rx(roll) with sinusoidal angles of m(t). The motion clock
/// m(t) = t, except around hovers and full stops: there m' falls smoothly to exactly 0 (a
/// smootherstep over the ramp), stays 0 while the robot stands still, and rises back to 1.
class Trajectory {
 public:
  /// duration_s: the sequence length, within which options.stops are placed (required when
  /// stops > 0).
  Trajectory(const MotionOptions& options, std::uint64_t seed, double duration_s = 0.0);
  /// State at t seconds after the start.
  [[nodiscard]] BodyState at(double t) const;
  /// The path parameter scale chosen so that the mean speed is options.speed_mps.
  [[nodiscard]] double kappa() const { return kappa_; }
  /// The motion clock m(t) and its first two derivatives (t, 1, 0 without hovers and stops).
  [[nodiscard]] std::array<double, 3> clock(double t) const;
  /// The stops placed inside the sequence, in time order (the start hover is not one of them).
  [[nodiscard]] const std::vector<Stop>& stops() const { return stops_; }
  /// The robot stands still in [0, start_hover_s()].
  [[nodiscard]] double start_hover_s() const { return hover_; }
  /// Deceleration and acceleration time around a hover or stop [s].
  [[nodiscard]] double ramp_s() const { return ramp_; }

 private:
  MotionOptions options_;
  std::array<SineSum, 3> path_;  ///< P(u) per axis
  SineSum yaw_, pitch_, roll_;   ///< angles of m [rad]
  double beta_ = 0, nu_ = 1, warp_phi_ = 0, kappa_ = 0;
  std::vector<Stop> stops_;
  double hover_ = 0.0, ramp_ = 1.0;
  bool has_clock_ = false;  ///< false: m(t) = t (the motion of scenarios without hovers and stops)
};

}  // namespace aquaev::sim
