#include "aquaev/frontend/stereo_matcher.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <opencv2/video/tracking.hpp>

#include "stopwatch.hpp"

namespace aquaev::frontend {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& t) {
  Eigen::Matrix3d s;
  s << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return s;
}

}  // namespace

StereoMatcher::StereoMatcher(const StereoOptions& options, const StereoRig& rig)
    : opt_(options), rig_(rig), offset_(options.epipolar_offset) {
  E_ = skew(rig_.T_cr_cl.translation()) * rig_.T_cr_cl.linear();
}

Eigen::Vector2f StereoMatcher::seed_disparity(const StereoQuery& q) const {
  if (opt_.initial_depth_m <= 0.0) return Eigen::Vector2f::Zero();
  const Eigen::Vector3d p_cl = opt_.initial_depth_m * q.xn_left.homogeneous();
  Eigen::Vector2d uv_r;
  if (!rig_.right->project(rig_.T_cr_cl * p_cl, uv_r)) return Eigen::Vector2f::Zero();
  return Eigen::Vector2f(q.uv_left.x - static_cast<float>(uv_r.x()),
                         q.uv_left.y - static_cast<float>(uv_r.y()));
}

std::optional<double> StereoMatcher::epipolar_distance_px(const Eigen::Vector2d& xn_l,
                                                          const Eigen::Vector2d& xn_r,
                                                          Eigen::Vector2d* normal) const {
  const Eigen::Vector3d line = E_ * xn_l.homogeneous();  // in the right normalized plane
  const double norm = line.head<2>().norm();
  if (!(norm > 0.0)) return std::nullopt;
  if (normal) *normal = line.head<2>() / norm;
  return xn_r.homogeneous().dot(line) / norm * rig_.right->fx();
}

bool StereoMatcher::positive_depth(const Eigen::Vector2d& xn_l, const Eigen::Vector2d& xn_r) const {
  const Eigen::Vector3d fl = xn_l.homogeneous();
  const Eigen::Vector3d fr = xn_r.homogeneous();
  if (opt_.require_positive_depth) {
    // Depths along both rays (left frame): lambda_l * fl - lambda_r * R^T fr = c_r.
    const Eigen::Matrix3d R_cl_cr = rig_.T_cr_cl.linear().transpose();
    const Eigen::Vector3d c_r = -(R_cl_cr * rig_.T_cr_cl.translation());
    Eigen::Matrix<double, 3, 2> A;
    A.col(0) = fl;
    A.col(1) = -(R_cl_cr * fr);
    const Eigen::Matrix2d AtA = A.transpose() * A;
    const double det = AtA.determinant();
    // Parallel rays (a point at infinity) are accepted; otherwise both depths must be positive.
    if (std::abs(det) > 1e-12 * AtA.squaredNorm()) {
      const Eigen::Vector2d lambda = AtA.inverse() * (A.transpose() * c_r);
      if (lambda.x() <= 0.0 || lambda.y() <= 0.0) return false;
    }
  }
  return true;
}

std::vector<StereoMatch> StereoMatcher::match(const std::vector<StereoQuery>& queries,
                                              const Pyramid& left, const Pyramid& right,
                                              StereoStats& stats) {
  const std::size_t n = queries.size();
  std::vector<StereoMatch> out(n);
  stats.attempted = static_cast<int>(n);
  if (n == 0) {
    prior_.update({}, {});
    return out;
  }
  detail::Stopwatch sw;

  // Eqs. 18-19: the per-feature prior d_hat and the KLT start p_l - d_hat.
  std::vector<cv::Point2f> pl(n), pr(n), pl_back(n);
  std::vector<Eigen::Vector2f> d_hat(n, Eigen::Vector2f::Zero());
  const bool adaptive = opt_.prior == PriorMode::kAdaptive;
  for (std::size_t i = 0; i < n; ++i) {
    pl[i] = queries[i].uv_left;
    if (adaptive) {
      if (const auto own = prior_.own(queries[i].id)) {  // Eq. 18, id in D_{k-1}
        d_hat[i] = *own;
        ++stats.prior_from_id;
      } else if (prior_.median()) {  // Eq. 18, otherwise: median of D_{k-1}
        d_hat[i] = *prior_.median();
        ++stats.prior_from_median;
      } else {  // nothing matched yet
        d_hat[i] = seed_disparity(queries[i]);
        ++stats.prior_from_seed;
      }
    }
    pr[i] = pl[i] - cv::Point2f(d_hat[i].x(), d_hat[i].y());
    out[i].start = pr[i];
  }
  stats.prior_ms = sw.lap();

  // KLT on the right TS from the prior, then right->left back from p_r + d_hat.
  std::vector<cv::Point2f> back_offset(n);
  for (std::size_t i = 0; i < n; ++i) back_offset[i] = cv::Point2f(d_hat[i].x(), d_hat[i].y());
  std::vector<unsigned char> converged, fb_ok;
  stats.klt_levels = motion_.levels(opt_.klt);
  stats.klt_retried = klt_forward_backward(left, right, pl, pr, back_offset, pl_back, converged,
                                           fb_ok, opt_.klt, stats.klt_levels, opt_.eps_fb_px);
  stats.klt_ms = sw.lap();
  std::vector<double> moved;  // how far the KLT went from its start: next frame's levels
  moved.reserve(n);

  const auto& eo = opt_.epipolar_offset;
  std::vector<std::uint64_t> ids;
  std::vector<Eigen::Vector2f> d_acc;
  ids.reserve(n);
  d_acc.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d uv_r(pr[i].x, pr[i].y);
    Eigen::Vector2d xn_r;
    if (converged[i] == 0 || !rig_.right->in_image(uv_r) || !rig_.right->undistort(uv_r, xn_r)) {
      ++stats.klt_failed;
      continue;
    }
    if (fb_ok[i] == 0) {  // paper: keep || p_l - p_l_hat || < eps_fb (<= here)
      ++stats.fb_rejected;
      continue;
    }
    // The signed epipolar distance, once: it votes for the offset estimate, the gate takes it
    // relative to the estimate, and the right point handed on is corrected by the estimate along
    // the line's normal (its distance drops by exactly the offset).
    Eigen::Vector2d normal;
    const auto d = epipolar_distance_px(queries[i].xn_left, xn_r, &normal);
    const double offset = eo.enabled ? offset_.offset_px() : 0.0;
    if (d && eo.enabled) offset_.vote(*d);
    if (d && offset != 0.0) xn_r -= (offset / rig_.right->fx()) * normal;
    const bool off_line =
        opt_.max_epipolar_px > 0.0 && d && std::abs(*d - offset) > opt_.max_epipolar_px;
    if (off_line || !positive_depth(queries[i].xn_left, xn_r)) {
      ++stats.gate_rejected;
      continue;
    }
    Eigen::Vector2d uv_r_out = uv_r;  // the right pixel of the corrected point
    if (offset != 0.0 && !rig_.right->project(xn_r.homogeneous(), uv_r_out)) {
      ++stats.gate_rejected;
      continue;
    }
    out[i].ok = true;
    out[i].uv_right =
        cv::Point2f(static_cast<float>(uv_r_out.x()), static_cast<float>(uv_r_out.y()));
    out[i].xn_right = xn_r;
    ids.push_back(queries[i].id);
    d_acc.emplace_back(pl[i].x - pr[i].x, pl[i].y - pr[i].y);  // Eq. 17
    const cv::Point2f step = pr[i] - out[i].start;
    moved.push_back(std::sqrt(static_cast<double>(step.dot(step))));
  }
  stats.matched = static_cast<int>(ids.size());
  if (eo.enabled) {
    offset_.end_frame();  // the estimate applies from the next frame on
    stats.epipolar_votes = offset_.frame_votes();
    stats.epipolar_offset_px = offset_.offset_px();
  }

  sw.lap();
  prior_.update(ids, d_acc);  // D_k for the next frame
  motion_.update(std::move(moved));
  stats.prior_ms += sw.lap();
  return out;
}

}  // namespace aquaev::frontend
