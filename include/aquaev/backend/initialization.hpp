#pragma once
/// \file Building blocks of (re-)initialisation: PnP on triangulated points and the short
/// visual-inertial alignment (gyroscope bias, then velocities and gravity with metric stereo
/// scale). The estimator calls these; they are free functions so that tests can drive them.

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/backend/options.hpp"
#include "aquaev/backend/preintegration.hpp"

namespace aquaev::backend {

/// Body pose from 3-D points (world) and their left-camera normalized observations by PnP RANSAC
/// (OpenCV), starting from `T_w_b_guess`. Nothing when fewer than pnp_min_inliers agree.
std::optional<Eigen::Isometry3d> solve_pnp(std::span<const Eigen::Vector3d> p_w,
                                           std::span<const Eigen::Vector2d> xn_left,
                                           const Eigen::Isometry3d& T_b_cl,
                                           const Eigen::Isometry3d& T_w_b_guess, double focal_px,
                                           const InitOptions& options, int* inliers = nullptr);

/// Gyroscope bias from body rotations R_w_b[k] and pre-integrations pre[k] from frame k-1 to k
/// (pre[0] unused): least squares of J_R_bg dbg = Log(dR^T R_{k-1}^T R_k), one Gauss-Newton step
/// from each pre-integration's linearisation bias (all must share it).
Eigen::Vector3d estimate_gyro_bias(std::span<const Eigen::Matrix3d> R_w_b,
                                   std::span<const Preintegration* const> pre);

/// Velocities and gravity of the alignment.
struct VelocityGravity {
  std::vector<Eigen::Vector3d> v_w;  ///< per frame, in the frame of the given poses
  Eigen::Vector3d g_w = Eigen::Vector3d::Zero();
  double g_norm_free = 0.0;  ///< |g| before the magnitude was fixed (a plausibility figure)
};

/// Linear least squares for v_k and g from metric poses and pre-integrations (pre[k]: k-1 -> k):
///   p_k - p_{k-1} - R_{k-1} dp = v_{k-1} dt + g dt^2 / 2,   R_{k-1} dv = v_k - v_{k-1} - g dt;
/// then |g| is fixed to g_norm and the velocities re-solved. Nothing when ill-posed.
std::optional<VelocityGravity> estimate_velocity_gravity(std::span<const Eigen::Isometry3d> T_w_b,
                                                         std::span<const Preintegration* const> pre,
                                                         double g_norm);

}  // namespace aquaev::backend
