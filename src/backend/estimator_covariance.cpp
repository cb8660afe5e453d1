/// Estimator: the covariance of the newest state, from the solve that produced it
/// (docs/backend.md, "Covariance").

#include <chrono>
#include <cmath>
#include <limits>

#include "aquaev/backend/covariance.hpp"
#include "aquaev/backend/estimator.hpp"

#include "estimator_state.hpp"

namespace aquaev::backend {

double FrameResult::position_sigma_m() const {
  if (covariance_dim < 6) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(covariance.topLeftCorner<3, 3>().trace());
}

double FrameResult::rotation_sigma_deg() const {
  if (covariance_dim < 6) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(covariance.block<3, 3>(3, 3).trace()) * 180.0 / M_PI;
}

void Estimator::newest_covariance(FrameResult& res) {
  const std::unique_ptr<SolveProblem> sp = std::move(last_solve_);
  res.covariance_dim = 0;
  if (!opt_.covariance.enabled || !sp || window_.empty()) return;
  const auto t0 = std::chrono::steady_clock::now();
  Frame& f = *window_.back();
  std::vector<double*> targets{f.pose};
  if (imu_active_ && sp->problem->HasParameterBlock(f.sb)) targets.push_back(f.sb);
  const auto cov = marginal_covariance(*sp->problem, targets);
  const Frame* prev = window_.size() >= 2 ? window_[window_.size() - 2].get() : nullptr;
  const bool compose = sp->motion_only && opt_.covariance.local_step == LocalCovariance::kComposed;
  if (cov &&
      (!compose || (prev && covariance_anchor_ && covariance_anchor_->frame_id == prev->id))) {
    // The pose manifold's tangent is [dp_w, dθ_b] (R <- R Exp(dθ_b)); ROS wants the rotation
    // about the world axes, R <- Exp(dθ_w) R, so dθ_w = R_w_b dθ_b.
    const auto n = static_cast<int>(cov->rows());
    Eigen::MatrixXd J = Eigen::MatrixXd::Identity(n, n);
    J.block<3, 3>(3, 3) = f.T_w_b().linear();
    Eigen::MatrixXd c = J * *cov * J.transpose();
    if (compose) {
      // The landmarks and frames the local step held move with the previous keyframe: a rigid
      // error [dp, dθ] (world) of it moves the newest position by dp - [p - p_kf]x dθ, its
      // rotation by dθ and its velocity by -[v]x dθ.
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, 6);
      A.topLeftCorner<3, 3>().setIdentity();
      A.block<3, 3>(0, 3) = -so3::skew(f.T_w_b().translation() - prev->T_w_b().translation());
      A.block<3, 3>(3, 3).setIdentity();
      if (n >= 9) A.block<3, 3>(6, 3) = -so3::skew(f.v());
      c += A * covariance_anchor_->pose * A.transpose();
    }
    res.covariance.setZero();
    res.covariance.topLeftCorner(n, n) = 0.5 * (c + c.transpose());
    res.covariance_dim = n;
    if (!sp->motion_only && f.keyframe) {
      covariance_anchor_ = CovarianceAnchor{f.id, res.covariance.topLeftCorner<6, 6>()};
    }
  }
  res.covariance_ms +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace aquaev::backend
