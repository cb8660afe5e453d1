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

/// p(t) = P(kappa * w(t)) with w(t) = t + (beta/nu) sin(nu t + phi) (speed varies, beta = 1 stops),
/// attitude R = Rz(yaw) Ry(pitch) Rx(roll) with sinusoidal angles.
class Trajectory {
 public:
  Trajectory(const MotionOptions& options, std::uint64_t seed);
  /// State at t seconds after the start.
  [[nodiscard]] BodyState at(double t) const;
  /// The path parameter scale chosen so that the mean speed is options.speed_mps.
  [[nodiscard]] double kappa() const { return kappa_; }

 private:
  MotionOptions options_;
  std::array<SineSum, 3> path_;  ///< P(u) per axis
  SineSum yaw_, pitch_, roll_;   ///< angles of t [rad]
  double beta_ = 0, nu_ = 1, warp_phi_ = 0, kappa_ = 0;
};

}  // namespace aquaev::sim
