#pragma once
/// \file SO(3) helpers (Eigen only): skew, exp/log, right Jacobian and its inverse.
///
/// Convention: rotations are perturbed on the right, R * Exp(dtheta); Jr is the right Jacobian,
/// Exp(phi + dphi) ~= Exp(phi) * Exp(Jr(phi) * dphi). See docs/backend.md.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace aquaev::backend::so3 {

/// Below this angle [rad] the series expansions are used.
inline constexpr double kSmallAngle = 1e-8;

/// The skew-symmetric matrix [w]x with [w]x v = w x v.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return S;
}

/// Exp: rotation vector -> rotation matrix (Rodrigues).
inline Eigen::Matrix3d exp(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta < kSmallAngle) return Eigen::Matrix3d::Identity() + W + 0.5 * W * W;
  return Eigen::Matrix3d::Identity() + std::sin(theta) / theta * W +
         (1.0 - std::cos(theta)) / (theta * theta) * W * W;
}

/// Exp as a unit quaternion.
inline Eigen::Quaterniond exp_quat(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  if (theta < kSmallAngle) {
    Eigen::Quaterniond q(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
    return q.normalized();
  }
  const Eigen::Vector3d axis = phi / theta;
  const double s = std::sin(0.5 * theta);
  return {std::cos(0.5 * theta), s * axis.x(), s * axis.y(), s * axis.z()};
}

/// Log of a unit quaternion: rotation vector with angle in [0, pi].
inline Eigen::Vector3d log(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double sn = v.norm();
  if (sn < kSmallAngle) return 2.0 * v / q.w();
  const double theta = 2.0 * std::atan2(sn, q.w());
  return theta / sn * v;
}

/// Log: rotation matrix -> rotation vector.
inline Eigen::Vector3d log(const Eigen::Matrix3d& R) { return log(Eigen::Quaterniond(R)); }

/// Right Jacobian Jr(phi).
inline Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta < 1e-5) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

/// Inverse of the right Jacobian Jr^{-1}(phi).
inline Eigen::Matrix3d right_jacobian_inv(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  if (theta < 1e-5) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 12.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + 0.5 * W +
         (1.0 / t2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta))) * W * W;
}

}  // namespace aquaev::backend::so3
