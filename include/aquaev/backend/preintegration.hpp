#pragma once
/// \file On-manifold IMU pre-integration between two frames (Forster et al., TRO 2017):
/// delta R/v/p in the body frame of the first frame, 15x15 covariance, bias Jacobians for the
/// first-order bias correction, and re-propagation when the linearisation bias moves.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/types.hpp"

namespace aquaev::backend {

/// Index of each 3-block in the 15-dim error state / IMU residual: [p, theta, v, ba, bg].
enum ImuBlock : int { kP = 0, kR = 3, kV = 6, kBa = 9, kBg = 12 };

using Matrix15d = Eigen::Matrix<double, 15, 15>;

/// Pre-integrated IMU measurements between frames i and j.
class Preintegration {
 public:
  /// Starts empty at the linearisation biases; noise densities are continuous-time (Kalibr).
  Preintegration(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg, const ImuNoise& noise);

  /// Integrates one step of length dt [s] with constant specific force and angular rate.
  void integrate(double dt, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyro);

  /// Re-integrates every stored step at new linearisation biases.
  void repropagate(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg);

  /// Appends the steps of `next` (which starts where this ends), integrated at this interval's
  /// linearisation biases: the same result as re-integrating all steps, at the cost of `next`.
  void append(const Preintegration& next);

  /// First-order bias-corrected deltas at biases (ba, bg).
  [[nodiscard]] Eigen::Matrix3d corrected_dR(const Eigen::Vector3d& bg) const;
  [[nodiscard]] Eigen::Vector3d corrected_dv(const Eigen::Vector3d& ba,
                                             const Eigen::Vector3d& bg) const;
  [[nodiscard]] Eigen::Vector3d corrected_dp(const Eigen::Vector3d& ba,
                                             const Eigen::Vector3d& bg) const;

  [[nodiscard]] double dt() const { return dt_; }
  [[nodiscard]] const Eigen::Matrix3d& dR() const { return dR_; }
  [[nodiscard]] const Eigen::Vector3d& dv() const { return dv_; }
  [[nodiscard]] const Eigen::Vector3d& dp() const { return dp_; }
  [[nodiscard]] const Eigen::Matrix3d& J_R_bg() const { return J_R_bg_; }
  [[nodiscard]] const Eigen::Matrix3d& J_v_ba() const { return J_v_ba_; }
  [[nodiscard]] const Eigen::Matrix3d& J_v_bg() const { return J_v_bg_; }
  [[nodiscard]] const Eigen::Matrix3d& J_p_ba() const { return J_p_ba_; }
  [[nodiscard]] const Eigen::Matrix3d& J_p_bg() const { return J_p_bg_; }
  /// Covariance of the 15-dim residual [p, theta, v, ba, bg].
  [[nodiscard]] const Matrix15d& covariance() const { return cov_; }
  [[nodiscard]] const Eigen::Vector3d& ba_lin() const { return ba_; }
  [[nodiscard]] const Eigen::Vector3d& bg_lin() const { return bg_; }
  [[nodiscard]] std::size_t steps() const { return steps_.size(); }

 private:
  struct Step {
    double dt;
    Eigen::Vector3d acc, gyro;
  };
  void reset();
  void propagate(const Step& s);

  ImuNoise noise_;
  Eigen::Vector3d ba_, bg_;
  std::vector<Step> steps_;
  double dt_ = 0.0;
  Eigen::Matrix3d dR_;
  Eigen::Vector3d dv_, dp_;
  Eigen::Matrix3d J_R_bg_, J_v_ba_, J_v_bg_, J_p_ba_, J_p_bg_;
  Matrix15d cov_;
};

/// Integrates IMU samples over [t0_ns, t1_ns] (IMU clock). `samples` are sorted by time and should
/// include the last sample at or before t0; each interval between consecutive samples is clipped
/// to [t0, t1] and integrated with the mean of its two samples; before the first / after the last
/// sample the nearest sample is held. Returns the number of steps integrated.
int integrate_samples(Preintegration& pre, std::span<const ImuSample> samples, TimeNs t0_ns,
                      TimeNs t1_ns);

}  // namespace aquaev::backend
