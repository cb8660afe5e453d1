#include "aquaev/backend/estimator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <set>

#include <fmt/format.h>

#include "aquaev/backend/initialization.hpp"
#include "aquaev/backend/marginalization.hpp"
#include "aquaev/backend/so3.hpp"
#include "aquaev/backend/triangulation.hpp"
#include "aquaev/core/time.hpp"

#include "estimator_state.hpp"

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
  auto pre = std::make_unique<Preintegration>(prev->ba(), prev->bg(),
                                              rig_.imu.scaled(opt_.imu.noise_scale));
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
  newest_held_ = frame.held;
  newest_still_measured_ = frame.held && frame.still_measured;
  newest_image_speed_px_s_ = frame.image_speed_px_s;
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

  Frame& cur = push_frame(std::move(f));
  cur.stationary = at_standstill(cur);
  res.stationary = cur.stationary;
  cur.keyframe = decide_keyframe(cur);
  if (!imu_active_) refine_with_pnp(cur);
  res.new_depths = seed_depths();
  repropagate_if_needed();
  estimate_newest(res, opt_.solver.solve_every_frame || cur.keyframe || window_.size() <= 2);
  trim_imu(frame.t_ns + rig_.time_offset_ns);

  if (opt_.use_imu && !imu_active_) {
    const int need = std::min(opt_.init.imu_alignment_frames, opt_.window.size);
    if (static_cast<int>(window_.size()) >= need && align_imu()) {
      state_ = TrackingState::kTracking;
      estimate_newest(res, true);
    }
  } else {
    state_ = TrackingState::kTracking;
  }
  fill_result(cur, res);
  return finish_frame(cur, res);
}

bool Estimator::at_standstill(const Frame& cur) const {
  const auto& z = opt_.zupt;
  if (!z.enabled || !imu_active_ || !newest_still_measured_ || !cur.pre || window_.size() < 2)
    return false;
  return newest_rate_deg_s_ <= z.max_rate_deg_s;
}

Estimator::Frame& Estimator::push_frame(std::unique_ptr<Frame> f) {
  Frame* prev = window_.back().get();
  std::unique_ptr<Preintegration> step = opt_.use_imu ? integrate_to(f->t_ns, prev) : nullptr;
  // The mean bias-corrected angular rate of this frame's own interval (before any merge) for
  // the standstill test.
  newest_rate_deg_s_ = std::numeric_limits<double>::infinity();
  if (step && step->dt() > 0.0) {
    const Eigen::Matrix3d dR = step->corrected_dR(prev->bg());
    newest_rate_deg_s_ = Eigen::AngleAxisd(dR).angle() / step->dt() * 180.0 / M_PI;
  }
  f->pre = std::move(step);
  predict(*f);
  predicted_ = {f->t_ns, f->T_w_b(), f->v(), f->ba(), f->bg()};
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
  return cur;
}

void Estimator::estimate_newest(FrameResult& res, bool full) {
  solve(res, !full);
  const auto& s = opt_.solver;
  if (!full && solve_budget_left_s(res) > 0.0 &&
      (outlier_ratio_ > s.escalate_outlier_ratio || res.reproj_rms_px > s.escalate_rms_px)) {
    // Many residuals disagree: maybe the state, not the tracks. Solve the window before removing
    // anything.
    ++stats_.escalations;
    res.escalated = true;
    full = true;
    solve(res, false);
  }
  // The failure check judges the solve before any observation was removed: an outlier policy
  // can always clean a window until it fits.
  frame_outlier_ratio_ = outlier_ratio_;
  if (!full) {
    remove_newest_outliers();
  } else if (remove_outliers(pending_outliers_) > 0 && opt_.window.resolve_after_outliers) {
    pending_outliers_.clear();
    solve(res, false);
  }
  pending_outliers_.clear();
  newest_covariance(res);  // of the solve that gave the pose
}

FrameResult Estimator::finish_frame(Frame& cur, FrameResult& res) {
  const Frame& prev = *window_[window_.size() - 2];
  Failure failure = check_failure(res, prev, cur);
  if (!newest_held_) prev_frame_ns_ = cur.t_ns;
  if (failure.kind != FailureKind::kNone && can_coast(failure, cur)) {
    coast(cur, res, failure.reason);
    failure = {};
  }
  if (failure.kind != FailureKind::kNone) {
    res.state = TrackingState::kLost;
    res.failure = failure.reason;
    res.pose_valid = false;
    res.covariance_dim = 0;
    reset_after_failure(failure);
    res.T_w_b = last_good_.T_w_b;
    res.reinitialisations = stats_.reinitialisations;
    return res;
  }
  if (!res.coasting) coast_since_ns_ = -1;
  res.state = state_;
  res.pose_valid = pose_reportable();
  if (!res.pose_valid || res.coasting) res.covariance_dim = 0;  // no solve gave this pose
  if (res.pose_valid) remember_good(cur);
  if (cur.keyframe) ++stats_.keyframes;
  int kf = 0;
  for (const auto& w : window_) kf += w->keyframe ? 1 : 0;
  if (kf > opt_.window.size) marginalize_oldest();
  res.reinitialisations = stats_.reinitialisations;
  return res;
}

void Estimator::remember_good(const Frame& f) {
  // Velocity of the last two good poses: the stereo-only estimator has no velocity state, and
  // a restart after a failure extrapolates with it (docs/backend.md: continuity).
  if (have_last_good_ && !imu_active_) {
    const double dt = to_seconds(f.t_ns - last_good_.t_ns);
    if (dt > 0.0)
      visual_velocity_ = (f.T_w_b().translation() - last_good_.T_w_b.translation()) / dt;
  }
  last_good_ = {f.t_ns, f.T_w_b(), imu_active_ ? f.v() : visual_velocity_, f.ba(), f.bg()};
  have_last_good_ = true;
}

bool Estimator::try_start(std::unique_ptr<Frame> f, FrameResult& res) {
  int ok = 0;
  for (const auto& [id, o] : f->obs)
    ok += triangulate_stereo(rig_, o, opt_.triangulation, right_correction()) ? 1 : 0;
  res.state = TrackingState::kInitializing;
  if (ok < opt_.init.min_stereo_points) return false;
  const State s0 = start_state(f->t_ns);
  f->set_T_w_b(s0.T_w_b);
  f->v() = s0.v;
  f->ba() = s0.ba;
  f->bg() = s0.bg;
  f->keyframe = true;
  window_.push_back(std::move(f));
  Frame& cur = *window_.back();
  prev_frame_ns_ = cur.t_ns;
  add_observations(cur);
  res.new_depths = seed_depths();
  for (int i = 0; i < 7; ++i) gauge_pose_(i) = cur.pose[i];
  gauge_ba_ = s0.ba;
  gauge_bg_ = s0.bg;
  have_gauge_ = true;
  prior_.reset();
  // IMU factors from this frame on: with the levelled start always (the world is levelled by the
  // accelerometer), with the alignment start after a visual failure whose IMU state was
  // consistent (the world stays aligned with gravity; no new alignment and no gap in the poses).
  const bool level = opt_.init.imu_start == ImuStart::kLevel;
  imu_active_ = opt_.use_imu && (level || (restart_.keep_alignment && ever_aligned_));
  ever_aligned_ = ever_aligned_ || imu_active_;
  gauge_v_ = s0.v;
  restart_.keep_alignment = false;
  state_ = opt_.use_imu && !imu_active_ ? TrackingState::kInitializing : TrackingState::kTracking;
  fill_result(cur, res);
  res.state = state_;
  res.pose_valid = pose_reportable();
  if (res.pose_valid) remember_good(cur);
  ++stats_.keyframes;
  return true;
}

Estimator::State Estimator::start_state(TimeNs t_ns) const {
  if (!restart_.valid) {  // the very first initialisation
    State s;
    s.t_ns = t_ns;
    s.T_w_b = levelled_start(t_ns);
    return s;
  }
  State s = restart_.state;
  const double dt = to_seconds(t_ns - s.t_ns);
  if (dt <= 0.0) return s;
  if (opt_.use_imu && restart_.keep_alignment) {
    ImuNoise noise = rig_.imu;
    Preintegration pre(s.ba, s.bg, noise);
    integrate_samples(pre, imu_, s.t_ns + rig_.time_offset_ns, t_ns + rig_.time_offset_ns);
    if (pre.dt() > 0.0) return propagate(s, pre);
  }
  // Constant velocity for at most init.max_extrapolation_s, then the pose stays.
  const double span = std::min(dt, opt_.init.max_extrapolation_s);
  s.T_w_b.translation() += s.v * span;
  s.t_ns = t_ns;
  return s;
}

Estimator::State Estimator::propagate(const State& s, const Preintegration& pre) const {
  const double dt = pre.dt();
  const Eigen::Vector3d g = gravity();
  State out = s;
  out.t_ns = s.t_ns + from_seconds(dt);
  out.T_w_b.linear() = s.T_w_b.linear() * pre.corrected_dR(s.bg);
  out.T_w_b.translation() = s.T_w_b.translation() + s.v * dt + 0.5 * g * dt * dt +
                            s.T_w_b.linear() * pre.corrected_dp(s.ba, s.bg);
  out.v = s.v + g * dt + s.T_w_b.linear() * pre.corrected_dv(s.ba, s.bg);
  return out;
}

Eigen::Isometry3d Estimator::levelled_start(TimeNs t_cam_ns) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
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
    const State s = propagate({prev.t_ns, prev.T_w_b(), prev.v(), prev.ba(), prev.bg()}, *f.pre);
    f.set_T_w_b(s.T_w_b);
    f.v() = s.v;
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

std::optional<Eigen::Isometry3d> Estimator::visual_pose(const Frame& f,
                                                        const Eigen::Isometry3d& guess,
                                                        int* inliers, int* candidates) const {
  std::vector<Eigen::Vector3d> pw;
  std::vector<Eigen::Vector2d> xn;
  for (const auto& [id, o] : f.obs) {
    const auto it = landmarks_.find(id);
    if (it == landmarks_.end() || !it->second.has_depth || it->second.anchor == f.id) continue;
    if (!frame_by_id(it->second.anchor)) continue;
    pw.push_back(landmark_world(it->second));
    xn.push_back(o.xn_left);
  }
  if (candidates) *candidates = static_cast<int>(pw.size());
  if (static_cast<int>(pw.size()) < opt_.init.pnp_min_inliers) return std::nullopt;
  return solve_pnp(pw, xn, rig_.T_b_cl, guess, rig_.left->fx(), opt_.init, inliers);
}

void Estimator::refine_with_pnp(Frame& f) const {
  const Eigen::Isometry3d guess = f.T_w_b();
  const auto T = visual_pose(f, guess);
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

// ---- outputs
// -------------------------------------------------------------------------------------
void Estimator::fill_result(const Frame& f, FrameResult& res) const {
  res.T_w_b = f.T_w_b();
  res.v_w = f.v();
  res.ba = f.ba();
  res.bg = f.bg();
  res.keyframe = f.keyframe;
  const Eigen::Vector2d c = right_correction();
  res.stereo_offset_px = rig_.right ? c.x() * rig_.right->fx() : 0.0;
  res.stereo_scale = c.y();
  int tri = 0, tracked = 0;
  std::vector<double> depths;
  const Eigen::Isometry3d T_cl_w = (f.T_w_b() * rig_.T_b_cl).inverse();
  for (const auto& [id, o] : f.obs) {
    const auto it = landmarks_.find(id);
    if (it == landmarks_.end() || !it->second.has_depth || !frame_by_id(it->second.anchor))
      continue;
    ++tri;
    tracked += it->second.anchor != f.id ? 1 : 0;
    const double z = (T_cl_w * landmark_world(it->second)).z();
    if (z > 0.0) depths.push_back(z);
  }
  res.triangulated = tri;
  res.tracked_landmarks = tracked;
  res.median_depth_m = 0.0;
  if (!depths.empty()) {
    const auto mid = depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 2);
    std::nth_element(depths.begin(), mid, depths.end());
    res.median_depth_m = *mid;
  }
}

std::vector<MapPoint> Estimator::map_points() const {
  std::vector<MapPoint> out = archive_;
  for (const auto& [id, l] : landmarks_) {
    if (l.has_depth && frame_by_id(l.anchor)) out.push_back({id, landmark_world(l), l.total_obs});
  }
  return out;
}

std::vector<MapPoint> Estimator::take_archived_points() {
  std::vector<MapPoint> out;
  out.swap(archive_);
  return out;
}

}  // namespace aquaev::backend
