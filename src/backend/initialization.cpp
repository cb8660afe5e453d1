#include "aquaev/backend/initialization.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "aquaev/backend/so3.hpp"

namespace aquaev::backend {

std::optional<Eigen::Isometry3d> solve_pnp(std::span<const Eigen::Vector3d> p_w,
                                           std::span<const Eigen::Vector2d> xn_left,
                                           const Eigen::Isometry3d& T_b_cl,
                                           const Eigen::Isometry3d& T_w_b_guess, double focal_px,
                                           const InitOptions& options, int* inliers) {
  if (inliers) *inliers = 0;
  const std::size_t n = std::min(p_w.size(), xn_left.size());
  if (n < static_cast<std::size_t>(std::max(options.pnp_min_inliers, 4))) return std::nullopt;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (std::size_t i = 0; i < n; ++i) {
    obj.emplace_back(p_w[i].x(), p_w[i].y(), p_w[i].z());
    img.emplace_back(xn_left[i].x(), xn_left[i].y());
  }
  const Eigen::Isometry3d T_cl_w = (T_w_b_guess * T_b_cl).inverse();
  cv::Mat R, rvec, tvec;
  cv::eigen2cv(Eigen::Matrix3d(T_cl_w.linear()), R);
  cv::Rodrigues(R, rvec);
  cv::eigen2cv(Eigen::Vector3d(T_cl_w.translation()), tvec);
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  std::vector<int> in;
  // RANSAC draws from OpenCV's thread-local generator: seed it so the same input gives the same
  // pose (the estimator is deterministic).
  cv::theRNG().state = options.pnp_seed;
  const bool ok =
      cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, true, options.pnp_iterations,
                         options.pnp_reproj_px / focal_px, 0.99, in, cv::SOLVEPNP_ITERATIVE);
  if (inliers) *inliers = static_cast<int>(in.size());
  if (!ok || static_cast<int>(in.size()) < options.pnp_min_inliers) return std::nullopt;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(tvec, te);
  if (!Re.allFinite() || !te.allFinite()) return std::nullopt;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Re;
  T.translation() = te;
  return T.inverse() * T_b_cl.inverse();
}

Eigen::Vector3d estimate_gyro_bias(std::span<const Eigen::Matrix3d> R_w_b,
                                   std::span<const Preintegration* const> pre) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg0 = Eigen::Vector3d::Zero();
  for (std::size_t k = 1; k < R_w_b.size() && k < pre.size(); ++k) {
    if (!pre[k]) continue;
    const Eigen::Matrix3d& J = pre[k]->J_R_bg();
    const Eigen::Vector3d r =
        so3::log(Eigen::Matrix3d(pre[k]->dR().transpose() * R_w_b[k - 1].transpose() * R_w_b[k]));
    A += J.transpose() * J;
    b += J.transpose() * r;
    bg0 = pre[k]->bg_lin();
  }
  if (A.determinant() < 1e-18) return bg0;
  return bg0 + A.ldlt().solve(b);
}

std::optional<VelocityGravity> estimate_velocity_gravity(std::span<const Eigen::Isometry3d> T_w_b,
                                                         std::span<const Preintegration* const> pre,
                                                         double g_norm) {
  const int n = static_cast<int>(T_w_b.size());
  if (n < 2 || static_cast<int>(pre.size()) < n) return std::nullopt;
  const auto solve = [&](bool with_g, const Eigen::Vector3d& g_fixed) -> Eigen::VectorXd {
    const int nx = 3 * n + (with_g ? 3 : 0);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6 * (n - 1), nx);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(6 * (n - 1));
    for (int k = 1; k < n; ++k) {
      const Preintegration& P = *pre[k];
      const double dt = P.dt();
      const Eigen::Matrix3d Ri = T_w_b[k - 1].linear();
      const int r = 6 * (k - 1);
      const double wp = 1.0 / std::max(dt, 1e-3);  // balance position and velocity rows
      // position row: v_{k-1} dt + g dt^2/2 = p_k - p_{k-1} - R dp
      A.block<3, 3>(r, 3 * (k - 1)) = wp * dt * Eigen::Matrix3d::Identity();
      Eigen::Vector3d bp = T_w_b[k].translation() - T_w_b[k - 1].translation() - Ri * P.dp();
      // velocity row: v_k - v_{k-1} - g dt = R dv
      A.block<3, 3>(r + 3, 3 * k) = Eigen::Matrix3d::Identity();
      A.block<3, 3>(r + 3, 3 * (k - 1)) = -Eigen::Matrix3d::Identity();
      Eigen::Vector3d bv = Ri * P.dv();
      if (with_g) {
        A.block<3, 3>(r, 3 * n) = wp * 0.5 * dt * dt * Eigen::Matrix3d::Identity();
        A.block<3, 3>(r + 3, 3 * n) = -dt * Eigen::Matrix3d::Identity();
      } else {
        bp -= 0.5 * dt * dt * g_fixed;
        bv += dt * g_fixed;
      }
      b.segment<3>(r) = wp * bp;
      b.segment<3>(r + 3) = bv;
    }
    return A.colPivHouseholderQr().solve(b);
  };
  const Eigen::VectorXd x = solve(true, Eigen::Vector3d::Zero());
  if (!x.allFinite()) return std::nullopt;
  VelocityGravity out;
  const Eigen::Vector3d g = x.tail<3>();
  out.g_norm_free = g.norm();
  if (out.g_norm_free < 1e-6) return std::nullopt;
  out.g_w = g / out.g_norm_free * g_norm;
  const Eigen::VectorXd xv = solve(false, out.g_w);
  if (!xv.allFinite()) return std::nullopt;
  for (int k = 0; k < n; ++k) out.v_w.push_back(xv.segment<3>(3 * k));
  return out;
}

}  // namespace aquaev::backend
