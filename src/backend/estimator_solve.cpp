/// Estimator: visual factors, gauge, the window solve and outlier removal.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <set>

#include <ceres/normal_prior.h>
#include <fmt/format.h>

#include "aquaev/backend/estimator.hpp"
#include "aquaev/backend/initialization.hpp"
#include "aquaev/backend/marginalization.hpp"
#include "aquaev/backend/so3.hpp"
#include "aquaev/backend/triangulation.hpp"
#include "aquaev/core/time.hpp"

#include "estimator_state.hpp"

namespace aquaev::backend {

// ---- visual factors
// ------------------------------------------------------------------------------
void Estimator::visual_factors(Landmark& l, std::vector<VisualFactor>& out,
                               const double* only_pose) const {
  const Frame* a = frame_by_id(l.anchor);
  if (!a) return;
  const double w = rig_.left->fx() / opt_.solver.pixel_sigma;
  const double wr = rig_.right->fx() / opt_.solver.pixel_sigma;
  const Eigen::Isometry3d T_b_cr = rig_.T_b_cr();
  double* pa = const_cast<double*>(a->pose);
  double* corr = correction_in_factors() ? right_correction_->data() : nullptr;
  for (const auto& f : window_) {
    const auto it = f->obs.find(l.id);
    if (it == f->obs.end()) continue;
    const FeatureObservation& o = it->second;
    double* pf = f->pose;
    if (f->id == a->id) {
      if (o.xn_right && !only_pose) {
        if (corr) {
          out.push_back({std::make_unique<RightAnchorFactor>(*o.xn_right, wr, l.bearing,
                                                             *o.xn_right, rig_.T_cr_cl, wr),
                         {&l.rho, corr},
                         l.id,
                         f->id});
        } else {
          out.push_back(
              {std::make_unique<StereoAnchorFactor>(l.bearing, *o.xn_right, rig_.T_cr_cl, wr),
               {&l.rho},
               l.id,
               f->id});
        }
      }
      continue;
    }
    if (only_pose && only_pose != pa && only_pose != pf) continue;
    out.push_back(
        {std::make_unique<ReprojectionFactor>(l.bearing, o.xn_left, rig_.T_b_cl, rig_.T_b_cl, w),
         {pa, pf, &l.rho},
         l.id,
         f->id});
    if (o.xn_right) {
      if (corr) {
        out.push_back({std::make_unique<RightReprojectionFactor>(
                           *o.xn_right, wr, l.bearing, *o.xn_right, rig_.T_b_cl, T_b_cr, wr),
                       {pa, pf, &l.rho, corr},
                       l.id,
                       f->id});
      } else {
        out.push_back(
            {std::make_unique<ReprojectionFactor>(l.bearing, *o.xn_right, rig_.T_b_cl, T_b_cr, wr),
             {pa, pf, &l.rho},
             l.id,
             f->id});
      }
    }
  }
}

std::unique_ptr<ceres::LossFunction> Estimator::make_loss() const {
  const double s = opt_.solver.loss_scale_px / opt_.solver.pixel_sigma;
  switch (opt_.solver.loss) {
    case RobustLoss::kHuber:
      return std::make_unique<ceres::HuberLoss>(s);
    case RobustLoss::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(s);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

std::vector<Estimator::GaugeFactor> Estimator::make_gauge(Frame& f) const {
  std::vector<GaugeFactor> out;
  const double w = opt_.window.gauge_weight;
  const Eigen::Vector3d p0 = gauge_pose_.head<3>();
  const Eigen::Quaterniond q0(gauge_pose_(6), gauge_pose_(3), gauge_pose_(4), gauge_pose_(5));
  if (!imu_active_) {
    out.push_back(
        {std::make_unique<PosePriorFactor>(p0, q0, Eigen::Matrix<double, 6, 1>::Constant(w)),
         {f.pose}});
    return out;
  }
  out.push_back({std::make_unique<YawPositionPriorFactor>(p0, q0, w, w), {f.pose}});
  if (opt_.init.velocity_prior_sigma_mps > 0.0) {
    out.push_back(
        {std::make_unique<VelocityPriorFactor>(gauge_v_, opt_.init.velocity_prior_sigma_mps),
         {f.sb}});
  }
  if (opt_.imu.acc_bias_prior_sigma > 0.0 && opt_.imu.gyro_bias_prior_sigma > 0.0) {
    out.push_back(
        {std::make_unique<BiasPriorFactor>(gauge_ba_, gauge_bg_, opt_.imu.acc_bias_prior_sigma,
                                           opt_.imu.gyro_bias_prior_sigma),
         {f.sb}});
  }
  return out;
}

std::unique_ptr<ceres::CostFunction> Estimator::smooth_motion(const Frame& a, const Frame& b,
                                                              const Frame& c) const {
  const auto& o = opt_.motion_prior;
  if (opt_.use_imu || !o.enabled) return nullptr;
  const double dt1 = to_seconds(b.t_ns - a.t_ns), dt2 = to_seconds(c.t_ns - b.t_ns);
  if (!(dt1 > 0.0) || !(dt2 > 0.0)) return nullptr;
  // A random walk of the velocity: over the mean interval its change has sigma x sqrt(interval).
  const double root = std::sqrt(0.5 * (dt1 + dt2));
  return std::make_unique<SmoothMotionFactor>(dt1, dt2, 1.0 / (o.acc_sigma * root),
                                              1.0 / (o.angular_acc_sigma * root));
}

// ---- solve
// ---------------------------------------------------------------------------------------
void Estimator::solve(FrameResult& res, bool motion_only) {
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  last_solve_.reset();
  last_solve_ = std::make_unique<SolveProblem>();
  SolveProblem& sp = *last_solve_;
  sp.problem = std::make_unique<ceres::Problem>(po);
  sp.loss = make_loss();
  sp.motion_only = motion_only;
  ceres::Problem& problem = *sp.problem;
  PoseManifold& manifold = sp.manifold;
  const auto& loss = sp.loss;
  for (auto& f : window_) {
    problem.AddParameterBlock(f->pose, kPoseSize, &manifold);
    if (imu_active_) {
      problem.AddParameterBlock(f->sb, kSpeedBiasSize);
    }
  }
  auto& owned = sp.owned;
  double* c = right_correction_->data();
  const bool prior_has_correction =
      prior_ && std::find(prior_->blocks.begin(), prior_->blocks.end(), c) != prior_->blocks.end();
  if (correction_in_factors() || prior_has_correction) {
    // The right camera's correction (StereoCalibOptions): estimated by full solves, held by
    // local steps; added before the marginalisation prior, which may refer to it.
    const auto& o = opt_.stereo_calib;
    problem.AddParameterBlock(c, 2);
    if (motion_only || !correction_estimated()) {
      problem.SetParameterBlockConstant(c);
    } else {
      if (!o.offset || !o.scale) {  // hold the entry that is not estimated
        sp.correction_manifold =
            std::make_unique<ceres::SubsetManifold>(2, std::vector<int>{o.offset ? 1 : 0});
        problem.SetManifold(c, sp.correction_manifold.get());
      }
      const double fx = rig_.right->fx();
      problem.SetParameterLowerBound(c, 0, -o.max_offset_px / fx);
      problem.SetParameterUpperBound(c, 0, o.max_offset_px / fx);
      problem.SetParameterLowerBound(c, 1, -o.max_scale);
      problem.SetParameterUpperBound(c, 1, o.max_scale);
      const Eigen::Vector2d w(fx / o.offset_sigma_px, 1.0 / o.scale_sigma);  // prior N(0, sigma)
      const ceres::Matrix A = w.asDiagonal();
      owned.push_back(std::make_unique<ceres::NormalPrior>(A, ceres::Vector::Zero(2)));
      problem.AddResidualBlock(owned.back().get(), nullptr, c);
    }
  }
  Frame& newest_frame = *window_.back();
  // The local (non-keyframe) step moves the newest state. With the IMU the previous frame's
  // velocity and biases move too (its pose is held), constrained by the IMU factors on both
  // sides: held entirely, the previous frame's velocity would pin the newest pose to dead
  // reckoning, which vision could not correct (docs/backend.md).
  Frame* free_sb = nullptr;
  if (motion_only && imu_active_ && opt_.solver.local_free_velocity && window_.size() >= 3) {
    free_sb = window_[window_.size() - 2].get();
  }
  if (motion_only) {
    for (auto& f : window_) {
      if (f.get() == &newest_frame) continue;
      problem.SetParameterBlockConstant(f->pose);
      if (imu_active_ && f.get() != free_sb) problem.SetParameterBlockConstant(f->sb);
    }
  }
  // Smooth motion without an IMU (MotionPriorOptions); the local step keeps the one factor that
  // moves (the newest frame's).
  const std::size_t first_triple_end = motion_only ? window_.size() - 1 : 2;
  for (std::size_t k = std::max<std::size_t>(first_triple_end, 2); k < window_.size(); ++k) {
    auto cost = smooth_motion(*window_[k - 2], *window_[k - 1], *window_[k]);
    if (!cost) continue;
    owned.push_back(std::move(cost));
    problem.AddResidualBlock(owned.back().get(), nullptr, window_[k - 2]->pose,
                             window_[k - 1]->pose, window_[k]->pose);
  }
  if (!motion_only && !prior_ && have_gauge_) {
    for (auto& g : make_gauge(*window_.front())) {
      owned.push_back(std::move(g.cost));
      problem.AddResidualBlock(owned.back().get(), nullptr, g.blocks);
    }
  }
  if (prior_ && !motion_only) {
    bool ok = true;
    for (double* b : prior_->blocks) ok = ok && problem.HasParameterBlock(b);
    if (ok) {
      owned.push_back(std::make_unique<MarginalizationFactor>(prior_));
      problem.AddResidualBlock(owned.back().get(), nullptr, prior_->blocks);
    }
  }
  if (imu_active_) {
    for (std::size_t k = 1; k < window_.size(); ++k) {
      Frame& i = *window_[k - 1];
      Frame& j = *window_[k];
      if (!j.pre || j.pre->dt() <= 0.0) continue;
      if (motion_only && &j != &newest_frame && &j != free_sb) continue;
      owned.push_back(std::make_unique<ImuFactor>(j.pre.get(), gravity()));
      problem.AddResidualBlock(owned.back().get(), nullptr, i.pose, i.sb, j.pose, j.sb);
    }
  }
  if (imu_active_) {  // zero-velocity priors at standstills (ZuptOptions)
    for (auto& f : window_) {
      if (!f->stationary || (motion_only && f.get() != &newest_frame && f.get() != free_sb))
        continue;
      owned.push_back(
          std::make_unique<VelocityPriorFactor>(Eigen::Vector3d::Zero(), opt_.zupt.sigma_mps));
      problem.AddResidualBlock(owned.back().get(), nullptr, f->sb);
    }
  }
  // Landmarks: usable ones, most observed first, capped.
  // Landmarks seen in the newest frame first (they constrain the pose being estimated), then the
  // most observed.
  const Frame& newest = *window_.back();
  struct Candidate {
    Landmark* l;
    bool in_newest;
  };
  std::vector<Candidate> candidates;
  {
    const auto counts = observation_counts();
    std::size_t k = 0;
    for (auto& [id, l] : landmarks_) {
      if (landmark_usable(l, counts[k++])) candidates.push_back({&l, newest.obs.count(id) > 0});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) {
                     if (a.in_newest != b.in_newest) return a.in_newest;
                     return a.l->total_obs > b.l->total_obs;
                   });
  if (static_cast<int>(candidates.size()) > opt_.window.max_landmarks) {
    candidates.resize(static_cast<std::size_t>(opt_.window.max_landmarks));
  }
  std::vector<Landmark*> lms;
  lms.reserve(candidates.size());
  for (const Candidate& cand : candidates) lms.push_back(cand.l);
  std::vector<VisualFactor>& vis = sp.vis;
  for (const Candidate& cand : candidates) {
    if (motion_only && !cand.in_newest) continue;
    problem.AddParameterBlock(&cand.l->rho, 1);
    problem.SetParameterLowerBound(&cand.l->rho, 0, 1.0 / (4.0 * opt_.triangulation.z_max_m));
    if (motion_only) problem.SetParameterBlockConstant(&cand.l->rho);
    // The local step keeps only the factors that see the newest frame.
    visual_factors(*cand.l, vis, motion_only ? newest_frame.pose : nullptr);
  }
  for (auto& v : vis) problem.AddResidualBlock(v.cost.get(), loss.get(), v.blocks);
  res.landmarks_in_solve = static_cast<int>(lms.size());

  ceres::Solver::Options so;
  so.linear_solver_type = (lms.empty() || motion_only) ? ceres::DENSE_QR : ceres::DENSE_SCHUR;
  // No explicit ordering: a ParameterBlockOrdering sorts blocks by address, which would make the
  // floating-point result depend on heap layout; Ceres' own Schur ordering is stable.
  so.max_num_iterations = opt_.solver.max_iterations;
  so.max_solver_time_in_seconds = std::max(solve_budget_left_s(res), 1e-4);
  so.num_threads = opt_.solver.num_threads;
  // With bounds (the inverse depths, the right camera's correction) Ceres' trust region runs a
  // projected Armijo line search on every step; its default cubic interpolation evaluates the
  // full gradient (every Jacobian) at the trial point, quadratic only the cost.
  so.line_search_interpolation_type = ceres::QUADRATIC;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.solver_iterations += static_cast<int>(summary.iterations.size()) - 1;

  // Reprojection statistics and outlier rejection (docs/backend.md: outlier policy).
  double sum2 = 0.0;
  int n_in = 0, n_all = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> outliers;  // (landmark, frame)
  for (auto& v : vis) {
    Eigen::Vector2d r;
    v.cost->Evaluate(v.blocks.data(), r.data(), nullptr);
    const double e = r.norm() * opt_.solver.pixel_sigma;
    ++n_all;
    if (!(e <= opt_.window.outlier_px)) {
      outliers.emplace_back(v.landmark, v.frame);
      continue;
    }
    sum2 += e * e;
    ++n_in;
  }
  for (Landmark* l : lms) {
    const double z = 1.0 / l->rho;
    if (motion_only && !newest.obs.count(l->id)) continue;
    if (z < opt_.triangulation.z_min_m * 0.5 || z > opt_.triangulation.z_max_m * 2.0) {
      l->has_depth = false;
      l->first_tried = true;
    }
  }
  // A solve removes nothing itself: estimate_newest decides (docs/backend.md, outliers).
  pending_outliers_ = std::move(outliers);
  res.reproj_rms_px = n_in > 0 ? std::sqrt(sum2 / n_in) : 0.0;
  outlier_ratio_ = n_all > 0 ? 1.0 - static_cast<double>(n_in) / n_all : 0.0;
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  res.solve_ms += ms;
  stats_.total_solve_ms += ms;
}

double Estimator::solve_budget_left_s(const FrameResult& res) const {
  return opt_.solver.max_solve_time_s - res.solve_ms * 1e-3;
}

int Estimator::remove_newest_outliers() {
  int removed = 0;
  Frame& newest = *window_.back();
  for (const auto& [lid, fid] : pending_outliers_) {
    const auto lit = landmarks_.find(lid);
    if (lit == landmarks_.end() || fid != newest.id) continue;
    if (opt_.window.outlier_policy == OutlierPolicy::kLandmark) {
      removed += lit->second.has_depth ? 1 : 0;
      lit->second.has_depth = false;
      lit->second.first_tried = true;
    } else {
      removed += static_cast<int>(newest.obs.erase(lid));
    }
  }
  pending_outliers_.clear();
  return removed;
}

int Estimator::remove_outliers(
    const std::vector<std::pair<std::uint64_t, std::uint64_t>>& outliers) {
  int removed = 0;
  const std::uint64_t newest_id = window_.back()->id;
  for (const auto& [lid, fid] : outliers) {
    const auto lit = landmarks_.find(lid);
    if (lit == landmarks_.end()) continue;
    Landmark& l = lit->second;
    if (opt_.window.outlier_policy == OutlierPolicy::kLandmark) {
      if (l.has_depth) ++removed;
      l.has_depth = false;
      l.first_tried = true;
      continue;
    }
    if (!l.has_depth) continue;  // already split or reset by an earlier residual
    if (fid == newest_id || fid == l.anchor) {
      // The newest end disagrees (or the anchor's own stereo match): split the track. Older
      // observations go; latest-first re-seeds the depth from the newest stereo match
      // (first-only mode never does: its landmark is lost, as in ESIO).
      for (auto& f : window_) {
        if (f->id != newest_id) f->obs.erase(lid);
      }
      l.has_depth = false;
      l.first_tried = true;
      ++removed;
    } else {
      for (auto& f : window_) {
        if (f->id == fid && f->obs.erase(lid) > 0) ++removed;
      }
    }
  }
  return removed;
}

}  // namespace aquaev::backend
