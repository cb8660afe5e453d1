/// Estimator: IMU alignment, failure detection and recovery.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <set>

#include <fmt/format.h>

#include "aquaev/backend/estimator.hpp"
#include "aquaev/backend/initialization.hpp"
#include "aquaev/backend/marginalization.hpp"
#include "aquaev/backend/so3.hpp"
#include "aquaev/backend/triangulation.hpp"
#include "aquaev/core/time.hpp"

#include "estimator_state.hpp"

namespace aquaev::backend {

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
  const Eigen::Vector3d ba0 = window_.front()->ba(), bg0 = window_.front()->bg();
  for (std::size_t k = 1; k < pre.size(); ++k) {
    if (!pre[k] || pre[k]->dt() <= 0.0) return false;
    window_[k]->pre->repropagate(ba0, bg0);
  }
  const Eigen::Vector3d bg = estimate_gyro_bias(R, pre);
  if (!bg.allFinite() || bg.norm() > opt_.failure.max_gyro_bias) {
    ++stats_.imu_alignment_rejections;
    return false;
  }
  for (std::size_t k = 1; k < pre.size(); ++k) window_[k]->pre->repropagate(ba0, bg);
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
    f.ba() = ba0;
    f.bg() = bg;
  }
  for (int i = 0; i < 7; ++i) gauge_pose_(i) = window_.front()->pose[i];
  gauge_ba_ = ba0;
  gauge_bg_ = bg;
  gauge_v_ = window_.front()->v();
  have_gauge_ = true;
  prior_.reset();
  imu_active_ = true;
  ever_aligned_ = true;
  ++stats_.imu_alignments;
  return true;
}

// ---- failure detection
// ---------------------------------------------------------------------------
Estimator::Failure Estimator::check_failure(const FrameResult& res, const Frame& prev,
                                            const Frame& cur) {
  const auto& F = opt_.failure;
  const double blind_s = to_seconds(cur.t_ns - prev_frame_ns_);
  const bool after_blind = blind_s > (imu_active_ ? F.max_blind_imu_s : F.max_blind_s);
  if (res.triangulated < F.min_tracked_landmarks ||
      (after_blind && res.tracked_landmarks < F.min_tracked_landmarks)) {
    ++stats_.failures_few_tracks;
    return {FailureKind::kFewLandmarks,
            fmt::format("too few tracked landmarks ({} with depth, {} anchored in earlier frames; "
                        "{:.2f} s since the previous frame)",
                        res.triangulated, res.tracked_landmarks, blind_s)};
  }
  if (res.reproj_rms_px > F.max_reproj_rms_px || frame_outlier_ratio_ > F.max_outlier_ratio) {
    ++stats_.failures_reprojection;
    return {FailureKind::kReprojection,
            fmt::format("reprojection error (rms {:.2f} px; outliers {:.0f} %)", res.reproj_rms_px,
                        100.0 * frame_outlier_ratio_)};
  }
  const Eigen::Isometry3d Tp = prev.T_w_b(), Tc = cur.T_w_b();
  if ((Tc.translation() - Tp.translation()).norm() > F.max_jump_m ||
      rotation_error(Tp, Tc).norm() > F.max_jump_rad || !Tc.matrix().allFinite()) {
    ++stats_.failures_jump;
    return {FailureKind::kState, "pose jump"};
  }
  if (const double px_s = velocity_image_speed(cur, res); px_s > 0.0) {
    const double measured = std::max(newest_image_speed_px_s_, F.image_speed_floor_px_s);
    if (px_s > F.max_image_speed_ratio * measured) {
      ++stats_.failures_velocity_bias;
      return {FailureKind::kState,
              fmt::format("velocity against image motion (|v| {:.2f} m/s would move the image "
                          "{:.0f} px/s; measured {:.0f} px/s)",
                          cur.v().norm(), px_s, newest_image_speed_px_s_)};
    }
  }
  if (imu_active_ && !plausible(cur.v(), cur.ba(), cur.bg())) {
    ++stats_.failures_velocity_bias;
    return {FailureKind::kState,
            fmt::format("implausible velocity or bias (|v| {:.2f} m/s; |ba| {:.2f}; |bg| {:.3f})",
                        cur.v().norm(), cur.ba().norm(), cur.bg().norm())};
  }
  return {};
}

double Estimator::velocity_image_speed(const Frame& cur, const FrameResult& res) const {
  if (!imu_active_ || opt_.failure.max_image_speed_ratio <= 0.0 || !(res.median_depth_m > 0.0))
    return 0.0;
  // The state's velocity in the left camera frame; its part across the optical axis moves the
  // image (rotation adds to the measured speed, so leaving it out keeps the check one-sided).
  const Eigen::Matrix3d R_w_cl = cur.T_w_b().linear() * rig_.T_b_cl.linear();
  const Eigen::Vector3d v_c = R_w_cl.transpose() * cur.v();
  return rig_.left->fx() * std::hypot(v_c.x(), v_c.y()) / res.median_depth_m;
}

bool Estimator::correction_used() const {
  return opt_.stereo_calib.enabled && rig_.right != nullptr;
}

bool Estimator::correction_estimated() const {
  const auto& o = opt_.stereo_calib;
  return correction_used() && (o.offset || o.scale) && (imu_active_ || o.without_imu);
}

bool Estimator::correction_in_factors() const {
  // Not while it is neither estimated nor different from zero: the factors are then the plain
  // ones, bit for bit (events only by default).
  return correction_estimated() || (correction_used() && !right_correction().isZero(0.0));
}

Eigen::Vector2d Estimator::right_correction() const {
  if (!correction_used()) return Eigen::Vector2d::Zero();
  return {(*right_correction_)[0], (*right_correction_)[1]};
}

bool Estimator::plausible(const Eigen::Vector3d& v, const Eigen::Vector3d& ba,
                          const Eigen::Vector3d& bg) const {
  const auto& F = opt_.failure;
  return v.allFinite() && ba.allFinite() && bg.allFinite() && v.norm() <= F.max_velocity_mps &&
         ba.norm() <= F.max_acc_bias && bg.norm() <= F.max_gyro_bias;
}

bool Estimator::can_coast(const Failure& failure, const Frame& cur) {
  if (failure.kind == FailureKind::kNone || failure.kind == FailureKind::kState || !imu_active_ ||
      opt_.failure.max_coast_s <= 0.0)
    return false;
  const TimeNs since = coast_since_ns_ >= 0 ? coast_since_ns_ : last_good_.t_ns;
  if (to_seconds(cur.t_ns - since) > opt_.failure.max_coast_s) return false;
  if (!plausible(predicted_.v, predicted_.ba, predicted_.bg)) return false;
  if (failure.kind == FailureKind::kReprojection) {
    // Vision and state disagree. When the tracks agree among themselves (PnP RANSAC with a
    // majority of inliers) it is the state that is wrong: no coasting on it; the restart takes the
    // visual pose.
    int inliers = 0, candidates = 0;
    const auto T = visual_pose(cur, predicted_.T_w_b, &inliers, &candidates);
    if (T && 2 * inliers >= candidates) {
      visual_restart_ = State{cur.t_ns, *T, Eigen::Vector3d::Zero(), predicted_.ba, predicted_.bg};
      return false;
    }
  }
  return true;
}

void Estimator::coast(Frame& cur, FrameResult& res, const std::string& reason) {
  if (coast_since_ns_ < 0) coast_since_ns_ = last_good_.t_ns;
  cur.set_T_w_b(predicted_.T_w_b);
  cur.v() = predicted_.v;
  if (cur.stationary && window_.size() >= 2) {  // a stop: where it stood, at rest
    cur.set_T_w_b(window_[window_.size() - 2]->T_w_b());
    cur.v().setZero();
  }
  cur.ba() = predicted_.ba;
  cur.bg() = predicted_.bg;
  cur.keyframe = false;  // a predicted pose anchors nothing
  // Landmarks that disagree with the predicted pose are split: their older observations go and
  // their depth is seeded again from the newest stereo match (latest-observation-first).
  const Eigen::Isometry3d T_cl_w = (cur.T_w_b() * rig_.T_b_cl).inverse();
  const double fx = rig_.left->fx();
  for (auto& [id, o] : cur.obs) {
    const auto it = landmarks_.find(id);
    if (it == landmarks_.end() || !it->second.has_depth || it->second.anchor == cur.id) continue;
    const Eigen::Vector3d p_c = T_cl_w * landmark_world(it->second);
    const double e = p_c.z() > 0.0 ? (p_c.head<2>() / p_c.z() - o.xn_left).norm() * fx
                                   : std::numeric_limits<double>::infinity();
    if (e <= opt_.window.outlier_px) continue;
    for (auto& f : window_) {
      if (f->id != cur.id) f->obs.erase(id);
    }
    it->second.has_depth = false;
    it->second.first_tried = true;
  }
  ++stats_.coasted_frames;
  res.coasting = true;
  res.failure = "coasting: " + reason;
  fill_result(cur, res);
}

void Estimator::reset_after_failure(const Failure& failure) {
  for (const auto& [id, l] : landmarks_) {
    if (l.has_depth && frame_by_id(l.anchor) && l.total_obs >= 3) {
      archive_.push_back({id, landmark_world(l), l.total_obs});
    }
  }
  // Where the next initialisation starts: a visual failure with a plausible IMU prediction
  // continues from that prediction, still aligned; otherwise from the last good state.
  restart_.valid = true;
  restart_.keep_alignment = false;
  restart_.state = last_good_;
  if (visual_restart_) {  // the tracks agreed on a pose the state did not predict
    restart_.state = *visual_restart_;
  } else if (failure.kind != FailureKind::kState && imu_active_ &&
             plausible(predicted_.v, predicted_.ba, predicted_.bg)) {
    restart_.state = predicted_;
    restart_.keep_alignment = true;
  }
  visual_restart_.reset();
  State& s = restart_.state;
  if (!plausible(Eigen::Vector3d::Zero(), s.ba, Eigen::Vector3d::Zero())) s.ba.setZero();
  if (!plausible(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), s.bg)) s.bg.setZero();
  if (!restart_.keep_alignment && opt_.use_imu) s.v.setZero();  // an alignment estimates it
  window_.clear();
  landmarks_.clear();
  prior_.reset();
  imu_active_ = false;
  have_gauge_ = false;
  coast_since_ns_ = -1;
  state_ = TrackingState::kInitializing;
  ++stats_.reinitialisations;
}

}  // namespace aquaev::backend
