#pragma once
/// \file Ceres factors of the sliding window, with analytic Jacobians (docs/backend.md derives
/// them; tests/unit/backend/test_backend_factors.cpp checks each against numerical derivatives).
///
/// Parameter blocks: pose [p_w_b (3), q_w_b (4: x y z w, Eigen order)] on PoseManifold;
/// speed-bias [v_w (3), ba (3), bg (3)]; inverse depth [rho (1)] of a landmark in its anchor
/// frame's left camera. Jacobians with respect to a pose are written in "lifted" form: the first
/// six columns hold d(residual)/d[dp, dtheta] for the perturbation p + dp, q * Exp(dtheta), and
/// the seventh column is zero; PoseManifold's PlusJacobian is [I6; 0], so Ceres recovers exactly
/// the tangent-space Jacobian.

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/ceres.h>

#include "aquaev/backend/preintegration.hpp"

namespace aquaev::backend {

inline constexpr int kPoseSize = 7;       ///< ambient size of a pose block
inline constexpr int kPoseTangent = 6;    ///< tangent size of a pose block
inline constexpr int kSpeedBiasSize = 9;  ///< v, ba, bg

/// SE(3) as R^3 x SO(3) with right-multiplied rotation increments (see file comment).
class PoseManifold final : public ceres::Manifold {
 public:
  [[nodiscard]] int AmbientSize() const override { return kPoseSize; }
  [[nodiscard]] int TangentSize() const override { return kPoseTangent; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// Reprojection of an inverse-depth landmark anchored in frame i's left camera into a camera of
/// frame j (left: temporal factor; right: stereo factor), i != j. Residual (2): sqrt_info *
/// (pi(p_cj) - xn_obs) on the normalized plane of the target camera. Blocks: pose_i, pose_j, rho.
class ReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 7, 1> {
 public:
  /// bearing_anchor: normalized (x/z, y/z) in the anchor left camera; xn_obs: normalized in the
  /// target camera; T_b_ca / T_b_ct: anchor / target camera in the body; sqrt_info: f / sigma_px.
  ReprojectionFactor(const Eigen::Vector2d& bearing_anchor, const Eigen::Vector2d& xn_obs,
                     const Eigen::Isometry3d& T_b_ca, const Eigen::Isometry3d& T_b_ct,
                     double sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector3d bearing_;
  Eigen::Vector2d obs_;
  Eigen::Matrix3d R_b_ca_, R_b_ct_;
  Eigen::Vector3d t_b_ca_, t_b_ct_;
  double sqrt_info_;
};

/// The anchor frame's own right-camera observation: depends on rho only. Residual (2).
class StereoAnchorFactor final : public ceres::SizedCostFunction<2, 1> {
 public:
  StereoAnchorFactor(const Eigen::Vector2d& bearing_anchor, const Eigen::Vector2d& xn_right,
                     const Eigen::Isometry3d& T_cr_cl, double sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector3d bearing_;
  Eigen::Vector2d obs_;
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
  double sqrt_info_;
};

/// A right-camera factor (ReprojectionFactor into the right camera, StereoAnchorFactor) with the
/// right camera's correction c = (b, s) (StereoCalibOptions) as one more parameter block of size
/// 2: the observation is modelled as (1 + s) * pi + (b, 0) on the right camera's normalized plane
/// instead of pi. With the base residual r0 = w (pi - obs): r = (1 + s) r0 + w (s obs + (b, 0)),
/// the base Jacobians scale by (1 + s), d r / d b = (w, 0) and d r / d s = w pi = r0 + w obs.
/// Blocks: Base's, then c. The base factor is built in place from `args` (its constructor's
/// arguments: the same observation and weight).
template <class Base, int... BaseBlocks>
class RightCorrectionFactor final : public ceres::SizedCostFunction<2, BaseBlocks..., 2> {
 public:
  template <class... Args>
  RightCorrectionFactor(const Eigen::Vector2d& xn_obs, double sqrt_info, Args&&... args)
      : base_(std::forward<Args>(args)...), obs_(xn_obs), w_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!base_.Evaluate(parameters, residuals, jacobians)) return false;
    constexpr std::size_t kC = sizeof...(BaseBlocks);
    constexpr int kSizes[] = {BaseBlocks...};
    const double b = parameters[kC][0], s = parameters[kC][1];
    Eigen::Map<Eigen::Vector2d> r(residuals);
    const Eigen::Vector2d r0 = r;
    r = (1.0 + s) * r0 + w_ * (s * obs_ + Eigen::Vector2d(b, 0.0));
    if (!jacobians) return true;
    for (std::size_t k = 0; k < kC; ++k) {
      if (!jacobians[k]) continue;
      for (int i = 0; i < 2 * kSizes[k]; ++i) jacobians[k][i] *= 1.0 + s;
    }
    if (jacobians[kC]) {  // row-major 2 x 2: [dr/db, dr/ds]
      const Eigen::Vector2d d_s = r0 + w_ * obs_;
      jacobians[kC][0] = w_;
      jacobians[kC][1] = d_s.x();
      jacobians[kC][2] = 0.0;
      jacobians[kC][3] = d_s.y();
    }
    return true;
  }

 private:
  Base base_;
  Eigen::Vector2d obs_;
  double w_;
};
using RightReprojectionFactor = RightCorrectionFactor<ReprojectionFactor, 7, 7, 1>;
using RightAnchorFactor = RightCorrectionFactor<StereoAnchorFactor, 1>;

/// IMU pre-integration factor between frames i and j. Residual (15) [p, theta, v, ba, bg] whitened
/// by the pre-integration covariance. Blocks: pose_i, speed_bias_i, pose_j, speed_bias_j.
class ImuFactor final : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  /// `pre` must outlive the factor. g_w: gravity vector in the world (0, 0, -g).
  ImuFactor(const Preintegration* pre, const Eigen::Vector3d& g_w);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Preintegration* pre_;
  Eigen::Vector3d g_;
  Eigen::Matrix<double, 15, 15> sqrt_info_;
};

/// Prior on one pose: residual (6) sqrt_info * [p - p0, Log(q0^-1 q)] (the gauge anchor).
class PosePriorFactor final : public ceres::SizedCostFunction<6, 7> {
 public:
  PosePriorFactor(const Eigen::Vector3d& p0, const Eigen::Quaterniond& q0,
                  const Eigen::Matrix<double, 6, 1>& sqrt_info_diag);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector3d p0_;
  Eigen::Quaterniond q0_;
  Eigen::Matrix<double, 6, 1> w_;
};

/// Smooth motion of three poses a, b, c at times t_a < t_b < t_c (MotionPriorOptions): the change
/// of the finite-difference velocity and of the body turn rate between the two intervals,
/// r = [w_p ((p_c - p_b) / dt2 - (p_b - p_a) / dt1); w_r (Log(R_b^T R_c) / dt2 -
/// Log(R_a^T R_b) / dt1)]. Jacobians for p <- p + dp, R <- R Exp(theta).
class SmoothMotionFactor final : public ceres::SizedCostFunction<6, 7, 7, 7> {
 public:
  SmoothMotionFactor(double dt1_s, double dt2_s, double w_p, double w_r);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double dt1_, dt2_, w_p_, w_r_;
};

/// Gauge of the visual-inertial window: position and world yaw of one pose, roll and pitch left to
/// gravity. r = [W_p (p - p0); w_yaw * e_z], e = Log(R R0^T) (world-frame rotation error);
/// d e / d theta = Jl^-1(e) R for R <- R Exp(theta).
class YawPositionPriorFactor final : public ceres::SizedCostFunction<4, 7> {
 public:
  YawPositionPriorFactor(const Eigen::Vector3d& p0, const Eigen::Quaterniond& q0, double w_p,
                         double w_yaw);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector3d p0_;
  Eigen::Matrix3d R0_;
  double w_p_, w_yaw_;
};

/// Prior on the IMU biases of one speed-bias block [v, b_a, b_g]:
/// r = [(b_a - b_a0) / sigma_a; (b_g - b_g0) / sigma_g].
class BiasPriorFactor final : public ceres::SizedCostFunction<6, 9> {
 public:
  BiasPriorFactor(const Eigen::Vector3d& ba0, const Eigen::Vector3d& bg0, double sigma_a,
                  double sigma_g);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector3d ba0_, bg0_;
  double wa_, wg_;
};

/// Prior on the velocity part of a speed-bias block: residual (v - v0) / sigma.
class VelocityPriorFactor final : public ceres::SizedCostFunction<3, 9> {
 public:
  VelocityPriorFactor(const Eigen::Vector3d& v0, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector3d v0_;
  double w_;
};

/// Linearised prior left by marginalisation: residual r0 + J * (x [-] x0) over kept blocks.
struct MarginalPrior {
  std::vector<double*> blocks;      ///< kept parameter blocks (addresses in the window)
  std::vector<int> sizes;           ///< their ambient sizes (7 = pose, otherwise Euclidean)
  std::vector<Eigen::VectorXd> x0;  ///< linearisation points
  Eigen::MatrixXd J;                ///< sqrt of the Schur complement (rank x tangent dim)
  Eigen::VectorXd r0;               ///< residual at x0
  [[nodiscard]] int tangent_dim() const;
};

/// The marginalisation prior as a Ceres factor.
class MarginalizationFactor final : public ceres::CostFunction {
 public:
  explicit MarginalizationFactor(std::shared_ptr<const MarginalPrior> prior);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::shared_ptr<const MarginalPrior> prior_;
};

/// Tangent size of a block of ambient size `ambient` (7 -> 6, else unchanged).
inline int tangent_size(int ambient) { return ambient == kPoseSize ? kPoseTangent : ambient; }

}  // namespace aquaev::backend
