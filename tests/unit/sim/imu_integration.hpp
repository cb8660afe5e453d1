#pragma once
/// \file Test helper: strapdown integration of simulated IMU samples (midpoint scheme), to check
/// that the IMU agrees with the ground-truth trajectory.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/core/time.hpp"
#include "aquaev/core/types.hpp"
#include "aquaev/sim/trajectory.hpp"

namespace aquaev::sim::testing {

/// Integrates samples from the state s0 at the first sample's time, removing the biases ba and
/// bg; returns the state at the last sample (position, velocity, attitude).
inline BodyState integrate_imu(const std::vector<ImuSample>& imu, const BodyState& s0,
                               const Eigen::Vector3d& ba, const Eigen::Vector3d& bg,
                               double gravity) {
  const Eigen::Vector3d g(0, 0, -gravity);
  BodyState s = s0;
  for (std::size_t k = 0; k + 1 < imu.size(); ++k) {
    const double dt = to_seconds(imu[k + 1].t_ns - imu[k].t_ns);
    const Eigen::Vector3d w = 0.5 * (imu[k].gyro + imu[k + 1].gyro) - bg;
    const Eigen::Matrix3d dR = Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix();
    const Eigen::Matrix3d R1 = w.norm() > 0 ? Eigen::Matrix3d(s.R_w_b * dR) : s.R_w_b;
    const Eigen::Vector3d a = 0.5 * (s.R_w_b * (imu[k].acc - ba) + R1 * (imu[k + 1].acc - ba)) + g;
    s.p_w += s.v_w * dt + 0.5 * a * dt * dt;
    s.v_w += a * dt;
    s.R_w_b = R1;
  }
  return s;
}

}  // namespace aquaev::sim::testing
