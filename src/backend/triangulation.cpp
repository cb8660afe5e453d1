#include "aquaev/backend/triangulation.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

namespace aquaev::backend {

std::optional<Eigen::Vector3d> triangulate_dlt(const Eigen::Matrix<double, 3, 4>& P1,
                                               const Eigen::Matrix<double, 3, 4>& P2,
                                               const Eigen::Vector2d& x1,
                                               const Eigen::Vector2d& x2) {
  Eigen::Matrix4d A;
  A.row(0) = x1.x() * P1.row(2) - P1.row(0);
  A.row(1) = x1.y() * P1.row(2) - P1.row(1);
  A.row(2) = x2.x() * P2.row(2) - P2.row(0);
  A.row(3) = x2.y() * P2.row(2) - P2.row(1);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (!X.allFinite() || std::abs(X.w()) < 1e-12) return std::nullopt;
  const Eigen::Vector3d p = X.head<3>() / X.w();
  if (!p.allFinite()) return std::nullopt;
  return p;
}

std::optional<StereoPoint> triangulate_stereo(const StereoRig& rig, const FeatureObservation& obs,
                                              const TriangulationOptions& options,
                                              const Eigen::Vector2d& right_correction) {
  if (!obs.xn_right || !obs.uv_right || !rig.left || !rig.right) return std::nullopt;
  const bool corrected = !right_correction.isZero(0.0);
  const Eigen::Vector2d xn_r =
      (*obs.xn_right - Eigen::Vector2d(right_correction.x(), 0.0)) / (1.0 + right_correction.y());
  Eigen::Vector2d uv_r_obs = *obs.uv_right;  // the observation's pixel, corrected likewise
  if (corrected && !rig.right->project(Eigen::Vector3d(xn_r.x(), xn_r.y(), 1.0), uv_r_obs))
    return std::nullopt;
  Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Zero();
  P1.leftCols<3>().setIdentity();
  const Eigen::Matrix<double, 3, 4> P2 = rig.T_cr_cl.matrix().topRows<3>();
  const auto p = triangulate_dlt(P1, P2, obs.xn_left, xn_r);
  if (!p) return std::nullopt;
  const Eigen::Vector3d p_cr = rig.T_cr_cl * *p;
  if (p->z() < options.z_min_m || p->z() > options.z_max_m) return std::nullopt;
  if (p_cr.z() < options.z_min_m || p_cr.z() > options.z_max_m) return std::nullopt;
  Eigen::Vector2d uv_l, uv_r;
  if (!rig.left->project(*p, uv_l) || !rig.right->project(p_cr, uv_r)) return std::nullopt;
  const double err = std::max((uv_l - obs.uv_left).norm(), (uv_r - uv_r_obs).norm());
  if (!(err <= options.max_reproj_px)) return std::nullopt;
  return StereoPoint{*p, err};
}

std::optional<DepthSeed> seed_depth(const StereoRig& rig,
                                    std::span<const FeatureObservation* const> history,
                                    const TriangulationOptions& options,
                                    const Eigen::Vector2d& right_correction) {
  if (history.empty()) return std::nullopt;
  if (options.mode == TriangulationMode::kFirstOnly) {
    if (history.front()->age != 0) return std::nullopt;
    if (auto p = triangulate_stereo(rig, *history.front(), options, right_correction))
      return DepthSeed{0, *p};
    return std::nullopt;
  }
  for (std::size_t k = history.size(); k-- > 0;) {  // newest first
    if (auto p = triangulate_stereo(rig, *history[k], options, right_correction))
      return DepthSeed{k, *p};
  }
  return std::nullopt;
}

}  // namespace aquaev::backend
