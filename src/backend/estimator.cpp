#include "aquaev/backend/estimator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <set>

#include <fmt/format.h>

#include "aquaev/backend/initialization.hpp"
#include "aquaev/backend/marginalization.hpp"
#include "aquaev/backend/so3.hpp"
#include "aquaev/backend/triangulation.hpp"
#include "aquaev/core/time.hpp"

namespace aquaev::backend {

const char* to_string(TrackingState s) {
  switch (s) {
    case TrackingState::kInitializing:
      return "initializing";
    case TrackingState::kTracking:
      return "tracking";
    case TrackingState::kLost:
      return "lost";
  }
  return "unknown";
}

struct Estimator::Frame {
  std::uint64_t id = 0;
  TimeNs t_ns = 0;
  double pose[kPoseSize] = {0, 0, 0, 0, 0, 0, 1};
  double sb[kSpeedBiasSize] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  std::unique_ptr<Preintegration> pre;  ///< from the previous window frame to this one
  bool keyframe = false;
  std::map<std::uint64_t, FeatureObservation> obs;

  [[nodiscard]] Eigen::Isometry3d T_w_b() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() =
        Eigen::Quaterniond(pose[6], pose[3], pose[4], pose[5]).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(pose[0], pose[1], pose[2]);
    return T;
  }
  void set_T_w_b(const Eigen::Isometry3d& T) {
    const Eigen::Quaterniond q(T.linear());
    pose[0] = T.translation().x();
    pose[1] = T.translation().y();
    pose[2] = T.translation().z();
    pose[3] = q.x();
    pose[4] = q.y();
    pose[5] = q.z();
    pose[6] = q.w();
  }
  Eigen::Map<Eigen::Vector3d> v() { return Eigen::Map<Eigen::Vector3d>(sb); }
  Eigen::Map<Eigen::Vector3d> ba() { return Eigen::Map<Eigen::Vector3d>(sb + 3); }
  Eigen::Map<Eigen::Vector3d> bg() { return Eigen::Map<Eigen::Vector3d>(sb + 6); }
  [[nodiscard]] Eigen::Vector3d v() const { return Eigen::Vector3d(sb[0], sb[1], sb[2]); }
  [[nodiscard]] Eigen::Vector3d ba() const { return Eigen::Vector3d(sb[3], sb[4], sb[5]); }
  [[nodiscard]] Eigen::Vector3d bg() const { return Eigen::Vector3d(sb[6], sb[7], sb[8]); }
};

struct Estimator::Landmark {
  std::uint64_t id = 0;
  bool has_depth = false;
  std::uint64_t anchor = 0;  ///< frame id
  Eigen::Vector2d bearing = Eigen::Vector2d::Zero();
  double rho = 1.0;          ///< inverse depth in the anchor's left camera
  bool first_tried = false;  ///< first-only mode: the first observation was tried
  int total_obs = 0;
};

namespace {
Eigen::Vector3d rotation_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return so3::log(Eigen::Matrix3d(a.linear().transpose() * b.linear()));
}
}  // namespace

Estimator::Estimator(StereoRig rig, BackendOptions options)
    : rig_(std::move(rig)), opt_(std::move(options)) {
  gauge_pose_ << 0, 0, 0, 0, 0, 0, 1;
}

Estimator::~Estimator() = default;

Eigen::Vector3d Estimator::gravity() const { return {0.0, 0.0, -opt_.imu.gravity_mps2}; }

const Estimator::Frame* Estimator::frame_by_id(std::uint64_t id) const {
  for (const auto& f : window_) {
    if (f->id == id) return f.get();
  }
  return nullptr;
}

std::size_t Estimator::index_of(std::uint64_t id) const {
  for (std::size_t i = 0; i < window_.size(); ++i) {
    if (window_[i]->id == id) return i;
  }
  return window_.size();
}

// ---- IMU buffer
// ----------------------------------------------------------------------------------
void Estimator::append_imu(const std::vector<ImuSample>& imu) {
  for (const auto& s : imu) {
    if (!s.acc.allFinite() || !s.gyro.allFinite()) continue;
    if (!imu_.empty() && s.t_ns <= imu_.back().t_ns) continue;  // keep strictly increasing
    imu_.push_back(s);
  }
}

void Estimator::trim_imu(TimeNs t_imu_ns) {
  // Keep the last sample at or before t (it starts the next interval) and everything after it.
  std::size_t keep = 0;
  for (std::size_t i = 0; i < imu_.size(); ++i) {
    if (imu_[i].t_ns <= t_imu_ns) keep = i;
  }
  if (keep > 0) imu_.erase(imu_.begin(), imu_.begin() + static_cast<std::ptrdiff_t>(keep));
}

std::unique_ptr<Preintegration> Estimator::integrate_to(TimeNs t_cam_ns, const Frame* prev) const {
  ImuNoise noise = rig_.imu;
  noise.acc_noise_density *= opt_.imu.noise_scale;
  noise.gyro_noise_density *= opt_.imu.noise_scale;
  noise.acc_random_walk *= opt_.imu.noise_scale;
  noise.gyro_random_walk *= opt_.imu.noise_scale;
  auto pre = std::make_unique<Preintegration>(prev->ba(), prev->bg(), noise);
  integrate_samples(*pre, imu_, prev->t_ns + rig_.time_offset_ns, t_cam_ns + rig_.time_offset_ns);
  return pre;
}

// ---- main entry
// ----------------------------------------------------------------------------------
FrameResult Estimator::add_frame(const FrameTracks& frame,
                                 const std::vector<ImuSample>& imu_since_last_frame) {
  FrameResult res;
  res.t_ns = frame.t_ns;
  res.features = static_cast<int>(frame.features.size());
  res.stereo = frame.stereo_count();
  ++stats_.frames;
  if (opt_.use_imu) append_imu(imu_since_last_frame);
  if (!window_.empty() && frame.t_ns <= window_.back()->t_ns) {  // out of order: ignore
    res.state = state_;
    res.failure = "non-increasing frame time";
    res.reinitialisations = stats_.reinitialisations;
    return res;
  }
  auto f = std::make_unique<Frame>();
  f->id = next_frame_id_++;
  f->t_ns = frame.t_ns;
  for (const auto& o : frame.features) {
    if (o.xn_left.allFinite()) f->obs.emplace(o.id, o);
  }

  if (window_.empty()) {
    try_start(std::move(f), res);
    trim_imu(frame.t_ns + rig_.time_offset_ns);
    res.reinitialisations = stats_.reinitialisations;
    return res;
  }

  Frame* prev = window_.back().get();
  std::unique_ptr<Preintegration> step = opt_.use_imu ? integrate_to(f->t_ns, prev) : nullptr;
  f->pre = std::move(step);
  predict(*f);
  // A newest frame that is not a keyframe leaves the window (VINS-style) once its successor is
  // in: its pre-integration is appended to the new interval, its landmarks re-anchored.
  const bool drop_prev = !prev->keyframe && window_.size() >= 2;
  if (drop_prev && f->pre && prev->pre) {
    auto merged = std::make_unique<Preintegration>(*prev->pre);
    merged->append(*f->pre);
    f->pre = std::move(merged);
  }
  window_.push_back(std::move(f));
  Frame& cur = *window_.back();
  add_observations(cur);
  if (drop_prev) drop_frame(window_.size() - 2);
  cur.keyframe = decide_keyframe(cur);
  if (!imu_active_) refine_with_pnp(cur);
  res.new_depths = seed_depths();
  repropagate_if_needed();
  const bool full = opt_.solver.solve_every_frame || cur.keyframe || window_.size() <= 2;
  solve(res, !full);
  trim_imu(frame.t_ns + rig_.time_offset_ns);

  if (opt_.use_imu && !imu_active_) {
    const int need = std::min(opt_.init.imu_alignment_frames, opt_.window.size);
    if (static_cast<int>(window_.size()) >= need && align_imu()) {
      state_ = TrackingState::kTracking;
      solve(res, false);
    }
  } else {
    state_ = TrackingState::kTracking;
  }

  fill_result(cur, res);
  const std::string failure = check_failure(res, *window_[window_.size() - 2], cur);
  prev_frame_ns_ = cur.t_ns;
  if (!failure.empty()) {
    res.state = TrackingState::kLost;
    res.failure = failure;
    res.pose_valid = false;
    reset_after_failure(last_good_pose_);
    res.T_w_b = last_good_pose_;
    res.reinitialisations = stats_.reinitialisations;
    return res;
  }
  res.state = state_;
  res.pose_valid = pose_reportable();
  if (res.pose_valid) {
    last_good_pose_ = cur.T_w_b();
    have_last_good_ = true;
    start_ba_ = cur.ba();
    start_bg_ = cur.bg();
  }
  if (cur.keyframe) ++stats_.keyframes;
  int kf = 0;
  for (const auto& w : window_) kf += w->keyframe ? 1 : 0;
  if (kf > opt_.window.size) marginalize_oldest();
  res.reinitialisations = stats_.reinitialisations;
  return res;
}

bool Estimator::try_start(std::unique_ptr<Frame> f, FrameResult& res) {
  int ok = 0;
  for (const auto& [id, o] : f->obs) ok += triangulate_stereo(rig_, o, opt_.triangulation) ? 1 : 0;
  res.state = TrackingState::kInitializing;
  if (ok < opt_.init.min_stereo_points) return false;
  f->set_T_w_b(have_last_good_ ? start_pose_ : levelled_start(f->t_ns));
  f->v().setZero();
  f->ba() = start_ba_;
  f->bg() = start_bg_;
  f->keyframe = true;
  window_.push_back(std::move(f));
  Frame& cur = *window_.back();
  prev_frame_ns_ = cur.t_ns;
  add_observations(cur);
  res.new_depths = seed_depths();
  for (int i = 0; i < 7; ++i) gauge_pose_(i) = cur.pose[i];
  have_gauge_ = true;
  prior_.reset();
  imu_active_ = false;
  state_ = opt_.use_imu ? TrackingState::kInitializing : TrackingState::kTracking;
  fill_result(cur, res);
  res.state = state_;
  res.pose_valid = pose_reportable();
  if (res.pose_valid) {
    last_good_pose_ = cur.T_w_b();
    have_last_good_ = true;
  }
  ++stats_.keyframes;
  return true;
}

Eigen::Isometry3d Estimator::levelled_start(TimeNs t_cam_ns) const {
  Eigen::Isometry3d T = start_pose_;
  if (!opt_.use_imu || opt_.init.level_window_s <= 0.0) return T;
  // At low acceleration the accelerometer reads the specific force -g in the body frame, i.e. it
  // points up: the smallest rotation taking it onto +z of the world. Yaw is unobservable; it is
  // whatever that smallest rotation gives.
  const TimeNs t_end = t_cam_ns + rig_.time_offset_ns;
  const TimeNs t_begin = t_end - from_seconds(opt_.init.level_window_s);
  Eigen::Vector3d f_b = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& s : imu_) {
    if (s.t_ns < t_begin || s.t_ns > t_end) continue;
    f_b += s.acc;
    ++n;
  }
  if (n == 0 || f_b.norm() < 1e-6) return T;
  T.linear() = Eigen::Quaterniond::FromTwoVectors(f_b, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

bool Estimator::pose_reportable() const {
  if (state_ == TrackingState::kTracking) return true;
  return state_ == TrackingState::kInitializing && opt_.use_imu &&
         opt_.init.report_before_alignment && !window_.empty();
}

void Estimator::predict(Frame& f) const {
  const Frame& prev = *window_.back();
  std::copy(std::begin(prev.pose), std::end(prev.pose), std::begin(f.pose));
  std::copy(std::begin(prev.sb), std::end(prev.sb), std::begin(f.sb));
  if (imu_active_ && f.pre && f.pre->dt() > 0.0) {
    const Eigen::Isometry3d Ti = prev.T_w_b();
    const double dt = f.pre->dt();
    const Eigen::Vector3d g = gravity();
    Eigen::Isometry3d Tj = Eigen::Isometry3d::Identity();
    Tj.linear() = Ti.linear() * f.pre->corrected_dR(prev.bg());
    Tj.translation() = Ti.translation() + prev.v() * dt + 0.5 * g * dt * dt +
                       Ti.linear() * f.pre->corrected_dp(prev.ba(), prev.bg());
    f.set_T_w_b(Tj);
    f.v() = prev.v() + g * dt + Ti.linear() * f.pre->corrected_dv(prev.ba(), prev.bg());
    return;
  }
  if (window_.size() >= 2) {  // constant velocity
    const Frame& pp = *window_[window_.size() - 2];
    const double dt_prev = to_seconds(prev.t_ns - pp.t_ns);
    const double dt = to_seconds(f.t_ns - prev.t_ns);
    if (dt_prev > 0.0) {
      const double s = dt / dt_prev;
      const Eigen::Isometry3d Tp = pp.T_w_b(), Ti = prev.T_w_b();
      const Eigen::Isometry3d d = Tp.inverse() * Ti;
      Eigen::Isometry3d ds = Eigen::Isometry3d::Identity();
      ds.linear() = so3::exp(s * so3::log(Eigen::Matrix3d(d.linear())));
      ds.translation() = s * d.translation();
      f.set_T_w_b(Ti * ds);
    }
  }
}

void Estimator::refine_with_pnp(Frame& f) const {
  std::vector<Eigen::Vector3d> pw;
  std::vector<Eigen::Vector2d> xn;
  for (const auto& [id, o] : f.obs) {
    const auto it = landmarks_.find(id);
    if (it == landmarks_.end() || !it->second.has_depth || it->second.anchor == f.id) continue;
    if (!frame_by_id(it->second.anchor)) continue;
    pw.push_back(landmark_world(it->second));
    xn.push_back(o.xn_left);
  }
  if (static_cast<int>(pw.size()) < opt_.init.pnp_min_inliers) return;
  const Eigen::Isometry3d guess = f.T_w_b();
  const auto T = solve_pnp(pw, xn, rig_.T_b_cl, guess, rig_.left->fx(), opt_.init);
  if (!T) return;
  if ((T->translation() - guess.translation()).norm() > opt_.failure.max_jump_m) return;
  if (rotation_error(*T, guess).norm() > opt_.failure.max_jump_rad) return;
  f.set_T_w_b(*T);
}

void Estimator::add_observations(Frame& f) {
  for (const auto& [id, o] : f.obs) {
    auto [it, inserted] = landmarks_.try_emplace(id);
    if (inserted) it->second.id = id;
    ++it->second.total_obs;
  }
}

bool Estimator::decide_keyframe(const Frame& f) const {
  const Frame* last_kf = nullptr;
  for (auto it = window_.rbegin(); it != window_.rend(); ++it) {
    if ((*it)->keyframe && (*it)->id != f.id) {
      last_kf = it->get();
      break;
    }
  }
  if (!last_kf) return true;
  int common = 0;
  double parallax = 0.0;
  for (const auto& [id, o] : f.obs) {
    const auto it = last_kf->obs.find(id);
    if (it == last_kf->obs.end()) continue;
    ++common;
    parallax += (o.xn_left - it->second.xn_left).norm() * rig_.left->fx();
  }
  if (common < opt_.window.keyframe_min_tracks) return true;
  if (parallax / common >= opt_.window.keyframe_parallax_px) return true;
  return to_seconds(f.t_ns - last_kf->t_ns) >= opt_.window.keyframe_max_interval_s;
}

int Estimator::seed_depths() {
  int seeded = 0;
  std::vector<const FeatureObservation*> hist;
  std::vector<const Frame*> hist_frames;
  for (auto& [id, l] : landmarks_) {
    if (l.has_depth) continue;
    if (opt_.triangulation.mode == TriangulationMode::kFirstOnly) {
      if (l.first_tried) continue;
      l.first_tried = true;
      const Frame& newest = *window_.back();
      const auto it = newest.obs.find(id);
      if (it == newest.obs.end()) continue;
      if (const auto p = triangulate_stereo(rig_, it->second, opt_.triangulation)) {
        l.has_depth = true;
        l.anchor = newest.id;
        l.bearing = it->second.xn_left;
        l.rho = 1.0 / p->p_cl.z();
        ++seeded;
      }
      continue;
    }
    hist.clear();
    hist_frames.clear();
    for (const auto& f : window_) {
      const auto it = f->obs.find(id);
      if (it == f->obs.end()) continue;
      hist.push_back(&it->second);
      hist_frames.push_back(f.get());
    }
    if (hist.empty()) continue;
    if (const auto s = seed_depth(rig_, hist, opt_.triangulation)) {
      l.has_depth = true;
      l.anchor = hist_frames[s->index]->id;
      l.bearing = hist[s->index]->xn_left;
      l.rho = 1.0 / s->point.p_cl.z();
      ++seeded;
    }
  }
  return seeded;
}

void Estimator::repropagate_if_needed() {
  for (std::size_t k = 1; k < window_.size(); ++k) {
    Frame& f = *window_[k];
    if (!f.pre) continue;
    const Frame& p = *window_[k - 1];
    if ((p.bg() - f.pre->bg_lin()).norm() > opt_.imu.repropagate_gyro_bias ||
        (p.ba() - f.pre->ba_lin()).norm() > opt_.imu.repropagate_acc_bias) {
      f.pre->repropagate(p.ba(), p.bg());
    }
  }
}

Eigen::Vector3d Estimator::landmark_world(const Landmark& l) const {
  const Frame* a = frame_by_id(l.anchor);
  const Eigen::Vector3d p_c = Eigen::Vector3d(l.bearing.x(), l.bearing.y(), 1.0) / l.rho;
  return a->T_w_b() * (rig_.T_b_cl * p_c);
}

bool Estimator::landmark_usable(const Landmark& l) const {
  if (!l.has_depth || !(l.rho > 0.0) || !frame_by_id(l.anchor)) return false;
  int n = 0;
  for (const auto& f : window_) {
    const auto it = f->obs.find(l.id);
    if (it == f->obs.end()) continue;
    n += it->second.xn_right ? 2 : 1;
  }
  return n >= opt_.window.min_observations;
}

// ---- visual factors
// ------------------------------------------------------------------------------
struct Estimator::VisualFactor {
  std::unique_ptr<ceres::CostFunction> cost;
  std::vector<double*> blocks;
  std::uint64_t landmark = 0;
  std::uint64_t frame = 0;  ///< id of the frame whose observation this is
};

void Estimator::visual_factors(Landmark& l, std::vector<VisualFactor>& out) const {
  const Frame* a = frame_by_id(l.anchor);
  if (!a) return;
  const double w = rig_.left->fx() / opt_.solver.pixel_sigma;
  const double wr = rig_.right->fx() / opt_.solver.pixel_sigma;
  const Eigen::Isometry3d T_b_cr = rig_.T_b_cr();
  double* pa = const_cast<double*>(a->pose);
  for (const auto& f : window_) {
    const auto it = f->obs.find(l.id);
    if (it == f->obs.end()) continue;
    const FeatureObservation& o = it->second;
    double* pf = f->pose;
    if (f->id == a->id) {
      if (o.xn_right) {
        out.push_back(
            {std::make_unique<StereoAnchorFactor>(l.bearing, *o.xn_right, rig_.T_cr_cl, wr),
             {&l.rho},
             l.id,
             f->id});
      }
      continue;
    }
    out.push_back(
        {std::make_unique<ReprojectionFactor>(l.bearing, o.xn_left, rig_.T_b_cl, rig_.T_b_cl, w),
         {pa, pf, &l.rho},
         l.id,
         f->id});
    if (o.xn_right) {
      out.push_back(
          {std::make_unique<ReprojectionFactor>(l.bearing, *o.xn_right, rig_.T_b_cl, T_b_cr, wr),
           {pa, pf, &l.rho},
           l.id,
           f->id});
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
  if (opt_.imu.acc_bias_prior_sigma > 0.0 && opt_.imu.gyro_bias_prior_sigma > 0.0) {
    out.push_back(
        {std::make_unique<BiasPriorFactor>(gauge_ba_, gauge_bg_, opt_.imu.acc_bias_prior_sigma,
                                           opt_.imu.gyro_bias_prior_sigma),
         {f.sb}});
  }
  return out;
}

// ---- solve
// ---------------------------------------------------------------------------------------
void Estimator::solve(FrameResult& res, bool motion_only, bool allow_resolve) {
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  PoseManifold manifold;
  const auto loss = make_loss();
  for (auto& f : window_) {
    problem.AddParameterBlock(f->pose, kPoseSize, &manifold);
    if (imu_active_) {
      problem.AddParameterBlock(f->sb, kSpeedBiasSize);
    }
  }
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  Frame& newest_frame = *window_.back();
  if (motion_only) {  // only the newest state moves; everything else is held
    for (auto& f : window_) {
      if (f.get() == &newest_frame) continue;
      problem.SetParameterBlockConstant(f->pose);
      if (imu_active_) problem.SetParameterBlockConstant(f->sb);
    }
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
      if (motion_only && &j != &newest_frame) continue;
      owned.push_back(std::make_unique<ImuFactor>(j.pre.get(), gravity()));
      problem.AddResidualBlock(owned.back().get(), nullptr, i.pose, i.sb, j.pose, j.sb);
    }
  }
  // Landmarks: usable ones, most observed first, capped.
  std::vector<Landmark*> lms;
  for (auto& [id, l] : landmarks_) {
    if (landmark_usable(l)) lms.push_back(&l);
  }
  // Landmarks seen in the newest frame first (they constrain the pose being estimated), then the
  // most observed.
  const Frame& newest = *window_.back();
  std::stable_sort(lms.begin(), lms.end(), [&newest](const Landmark* a, const Landmark* b) {
    const bool na = newest.obs.count(a->id) > 0, nb = newest.obs.count(b->id) > 0;
    if (na != nb) return na;
    return a->total_obs > b->total_obs;
  });
  if (static_cast<int>(lms.size()) > opt_.window.max_landmarks) {
    lms.resize(static_cast<std::size_t>(opt_.window.max_landmarks));
  }
  std::vector<VisualFactor> vis;
  for (Landmark* l : lms) {
    if (motion_only && !newest.obs.count(l->id)) continue;
    problem.AddParameterBlock(&l->rho, 1);
    problem.SetParameterLowerBound(&l->rho, 0, 1.0 / (4.0 * opt_.triangulation.z_max_m));
    if (motion_only) problem.SetParameterBlockConstant(&l->rho);
    visual_factors(*l, vis);
  }
  if (motion_only) {  // keep the factors that see the newest frame
    std::erase_if(vis, [&](const VisualFactor& v) {
      return std::find(v.blocks.begin(), v.blocks.end(), newest_frame.pose) == v.blocks.end();
    });
  }
  for (auto& v : vis) problem.AddResidualBlock(v.cost.get(), loss.get(), v.blocks);
  res.landmarks_in_solve = static_cast<int>(lms.size());

  ceres::Solver::Options so;
  so.linear_solver_type = (lms.empty() || motion_only) ? ceres::DENSE_QR : ceres::DENSE_SCHUR;
  // No explicit ordering: a ParameterBlockOrdering sorts blocks by address, which would make the
  // floating-point result depend on heap layout; Ceres' own Schur ordering is stable.
  so.max_num_iterations = opt_.solver.max_iterations;
  so.max_solver_time_in_seconds = opt_.solver.max_solve_time_s;
  so.num_threads = opt_.solver.num_threads;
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
  const int removed = remove_outliers(outliers, motion_only);
  res.reproj_rms_px = n_in > 0 ? std::sqrt(sum2 / n_in) : 0.0;
  outlier_ratio_ = n_all > 0 ? 1.0 - static_cast<double>(n_in) / n_all : 0.0;
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  res.solve_ms += ms;
  stats_.total_solve_ms += ms;
  if (removed > 0 && allow_resolve && !motion_only && opt_.window.resolve_after_outliers) {
    solve(res, motion_only, false);
  }
}

int Estimator::remove_outliers(const std::vector<std::pair<std::uint64_t, std::uint64_t>>& outliers,
                               bool motion_only) {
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
    } else if (!motion_only) {
      for (auto& f : window_) {
        if (f->id == fid && f->obs.erase(lid) > 0) ++removed;
      }
    }
  }
  return removed;
}

// ---- IMU alignment
// -------------------------------------------------------------------------------
bool Estimator::align_imu() {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Isometry3d> T;
  std::vector<const Preintegration*> pre;
  for (const auto& f : window_) {
    R.push_back(f->T_w_b().linear());
    T.push_back(f->T_w_b());
    pre.push_back(f->pre.get());
  }
  for (std::size_t k = 1; k < pre.size(); ++k) {
    if (!pre[k] || pre[k]->dt() <= 0.0) return false;
    window_[k]->pre->repropagate(start_ba_, start_bg_);
  }
  const Eigen::Vector3d bg = estimate_gyro_bias(R, pre);
  if (!bg.allFinite() || bg.norm() > opt_.failure.max_gyro_bias) {
    ++stats_.imu_alignment_rejections;
    return false;
  }
  for (std::size_t k = 1; k < pre.size(); ++k) window_[k]->pre->repropagate(start_ba_, bg);
  const auto vg = estimate_velocity_gravity(T, pre, opt_.imu.gravity_mps2);
  if (!vg || std::abs(vg->g_norm_free - opt_.imu.gravity_mps2) / opt_.imu.gravity_mps2 >
                 opt_.init.max_gravity_error) {
    ++stats_.imu_alignment_rejections;
    return false;
  }
  const Eigen::Matrix3d R_align =
      Eigen::Quaterniond::FromTwoVectors(vg->g_w, Eigen::Vector3d(0.0, 0.0, -1.0))
          .toRotationMatrix();
  const Eigen::Vector3d pivot = T.front().translation();
  for (std::size_t k = 0; k < window_.size(); ++k) {
    Frame& f = *window_[k];
    Eigen::Isometry3d Tk = T[k];
    Tk.linear() = R_align * Tk.linear();
    Tk.translation() = R_align * (Tk.translation() - pivot) + pivot;
    f.set_T_w_b(Tk);
    f.v() = R_align * vg->v_w[k];
    f.ba() = start_ba_;
    f.bg() = bg;
  }
  for (int i = 0; i < 7; ++i) gauge_pose_(i) = window_.front()->pose[i];
  gauge_ba_ = start_ba_;
  gauge_bg_ = bg;
  have_gauge_ = true;
  prior_.reset();
  imu_active_ = true;
  ever_aligned_ = true;
  ++stats_.imu_alignments;
  return true;
}

// ---- failure detection
// ---------------------------------------------------------------------------
std::string Estimator::check_failure(const FrameResult& res, const Frame& prev, const Frame& cur) {
  const auto& F = opt_.failure;
  const double blind_s = to_seconds(cur.t_ns - prev_frame_ns_);
  const bool after_blind = blind_s > (imu_active_ ? F.max_blind_imu_s : F.max_blind_s);
  if (res.triangulated < F.min_tracked_landmarks ||
      (after_blind && res.tracked_landmarks < F.min_tracked_landmarks)) {
    ++stats_.failures_few_tracks;
    return fmt::format(
        "too few tracked landmarks ({} with depth, {} anchored in earlier frames; {:.2f} s since "
        "the previous frame)",
        res.triangulated, res.tracked_landmarks, blind_s);
  }
  if (res.reproj_rms_px > F.max_reproj_rms_px || outlier_ratio_ > F.max_outlier_ratio) {
    ++stats_.failures_reprojection;
    return fmt::format("reprojection error (rms {:.2f} px; outliers {:.0f} %)", res.reproj_rms_px,
                       100.0 * outlier_ratio_);
  }
  const Eigen::Isometry3d Tp = prev.T_w_b(), Tc = cur.T_w_b();
  if ((Tc.translation() - Tp.translation()).norm() > F.max_jump_m ||
      rotation_error(Tp, Tc).norm() > F.max_jump_rad || !Tc.matrix().allFinite()) {
    ++stats_.failures_jump;
    return "pose jump";
  }
  if (imu_active_ && (cur.v().norm() > F.max_velocity_mps || cur.ba().norm() > F.max_acc_bias ||
                      cur.bg().norm() > F.max_gyro_bias || !cur.v().allFinite())) {
    ++stats_.failures_velocity_bias;
    return fmt::format("implausible velocity or bias (|v| {:.2f} m/s; |ba| {:.2f}; |bg| {:.3f})",
                       cur.v().norm(), cur.ba().norm(), cur.bg().norm());
  }
  return {};
}

void Estimator::reset_after_failure(const Eigen::Isometry3d& last_good) {
  for (const auto& [id, l] : landmarks_) {
    if (l.has_depth && frame_by_id(l.anchor) && l.total_obs >= 3) {
      archive_.push_back({id, landmark_world(l), l.total_obs});
    }
  }
  window_.clear();
  landmarks_.clear();
  prior_.reset();
  imu_active_ = false;
  have_gauge_ = false;
  start_pose_ = last_good;
  if (start_bg_.norm() > opt_.failure.max_gyro_bias || !start_bg_.allFinite()) start_bg_.setZero();
  if (start_ba_.norm() > opt_.failure.max_acc_bias || !start_ba_.allFinite()) start_ba_.setZero();
  state_ = TrackingState::kInitializing;
  ++stats_.reinitialisations;
}

// ---- window maintenance
// --------------------------------------------------------------------------
void Estimator::marginalize_oldest() {
  Frame& old = *window_.front();
  if (opt_.window.marginalize && window_.size() >= 2) {
    Marginalizer m;
    std::vector<std::unique_ptr<ceres::CostFunction>> owned;
    const auto loss = make_loss();
    std::set<const double*> marg = {old.pose};
    if (prior_) {
      owned.push_back(std::make_unique<MarginalizationFactor>(prior_));
      m.add(owned.back().get(), nullptr, prior_->blocks);
      for (double* b : prior_->blocks) {
        if (b == old.sb) marg.insert(old.sb);
      }
    } else if (have_gauge_) {
      for (auto& g : make_gauge(old)) {
        owned.push_back(std::move(g.cost));
        m.add(owned.back().get(), nullptr, g.blocks);
        if (g.blocks.front() == old.sb) marg.insert(old.sb);
      }
    }
    Frame& next = *window_[1];
    if (imu_active_ && next.pre && next.pre->dt() > 0.0) {
      owned.push_back(std::make_unique<ImuFactor>(next.pre.get(), gravity()));
      m.add(owned.back().get(), nullptr, {old.pose, old.sb, next.pose, next.sb});
      marg.insert(old.sb);
    }
    std::vector<VisualFactor> vis;
    std::vector<std::uint64_t> marginalised_landmarks;
    for (auto& [id, l] : landmarks_) {
      if (l.anchor != old.id || !landmark_usable(l)) continue;
      visual_factors(l, vis);
      marg.insert(&l.rho);
      marginalised_landmarks.push_back(id);
    }
    for (auto& v : vis) m.add(v.cost.get(), loss.get(), v.blocks);
    prior_ = m.marginalize(marg);
    if (prior_) {  // a prior must only touch frames that stay in the window
      for (double* b : prior_->blocks) {
        bool found = false;
        for (std::size_t k = 1; k < window_.size(); ++k) {
          found = found || b == window_[k]->pose || b == window_[k]->sb;
        }
        if (!found) {
          prior_.reset();
          break;
        }
      }
    }
    if (prior_) have_gauge_ = false;
    if (prior_ && opt_.window.marginalized_landmarks == MarginalizedLandmarks::kRestart) {
      // Their observations in the window are in the prior now: keep only the newest frame's, as
      // the start of a new landmark (depth re-seeded from its stereo match), so no observation
      // is counted twice.
      const std::uint64_t newest_id = window_.back()->id;
      for (const std::uint64_t id : marginalised_landmarks) {
        Landmark& l = landmarks_.at(id);
        for (auto& f : window_) {
          if (f->id != newest_id) f->obs.erase(id);
        }
        archive_.push_back({id, landmark_world(l), l.total_obs});
        l.has_depth = false;
        l.first_tried = false;
        l.total_obs = 1;
        ++stats_.restarted_landmarks;
      }
    }
    ++stats_.marginalisations;
  } else {
    prior_.reset();
  }
  if (!prior_) {  // keep the gauge on the new oldest frame
    for (int i = 0; i < 7; ++i) gauge_pose_(i) = window_[1]->pose[i];
    gauge_ba_ = window_[1]->ba();
    gauge_bg_ = window_[1]->bg();
    have_gauge_ = true;
  }
  window_[1]->pre.reset();
  reanchor_or_remove(old.id, 0);
  window_.pop_front();
  remove_unobserved();
}

void Estimator::drop_frame(std::size_t index) {
  const std::uint64_t id = window_[index]->id;
  reanchor_or_remove(id, index);
  window_.erase(window_.begin() + static_cast<std::ptrdiff_t>(index));
  remove_unobserved();
  ++stats_.dropped_frames;
}

void Estimator::reanchor_or_remove(std::uint64_t removed_id, std::size_t removed_index) {
  for (auto& [id, l] : landmarks_) {
    if (!l.has_depth || l.anchor != removed_id) continue;
    const Eigen::Vector3d p_w = landmark_world(l);
    const Frame* best = nullptr;
    std::size_t best_d = window_.size() + 1;
    for (std::size_t k = 0; k < window_.size(); ++k) {
      if (k == removed_index || !window_[k]->obs.count(id)) continue;
      const std::size_t d = k > removed_index ? k - removed_index : removed_index - k;
      if (d < best_d) {
        best_d = d;
        best = window_[k].get();
      }
    }
    l.has_depth = false;
    if (!best) continue;
    const Eigen::Vector3d p_c = (best->T_w_b() * rig_.T_b_cl).inverse() * p_w;
    if (!(p_c.z() > 0.5 * opt_.triangulation.z_min_m)) continue;
    l.has_depth = true;
    l.anchor = best->id;
    l.bearing = best->obs.at(id).xn_left;
    l.rho = 1.0 / p_c.z();
  }
}

void Estimator::remove_unobserved() {
  for (auto it = landmarks_.begin(); it != landmarks_.end();) {
    bool seen = false;
    for (const auto& f : window_) seen = seen || f->obs.count(it->first) > 0;
    if (seen) {
      ++it;
      continue;
    }
    if (it->second.has_depth && frame_by_id(it->second.anchor) && it->second.total_obs >= 3) {
      archive_.push_back({it->first, landmark_world(it->second), it->second.total_obs});
    }
    it = landmarks_.erase(it);
  }
}

// ---- outputs
// -------------------------------------------------------------------------------------
void Estimator::fill_result(const Frame& f, FrameResult& res) const {
  res.T_w_b = f.T_w_b();
  res.v_w = f.v();
  res.ba = f.ba();
  res.bg = f.bg();
  res.keyframe = f.keyframe;
  int tri = 0, tracked = 0;
  for (const auto& [id, o] : f.obs) {
    const auto it = landmarks_.find(id);
    if (it == landmarks_.end() || !it->second.has_depth) continue;
    ++tri;
    tracked += it->second.anchor != f.id ? 1 : 0;
  }
  res.triangulated = tri;
  res.tracked_landmarks = tracked;
}

std::vector<MapPoint> Estimator::map_points() const {
  std::vector<MapPoint> out = archive_;
  for (const auto& [id, l] : landmarks_) {
    if (l.has_depth && frame_by_id(l.anchor)) out.push_back({id, landmark_world(l), l.total_obs});
  }
  return out;
}

}  // namespace aquaev::backend
