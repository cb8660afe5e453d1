/// Estimator: landmark depths, marginalisation and removal of frames from the window.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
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
      if (const auto p =
              triangulate_stereo(rig_, it->second, opt_.triangulation, right_correction())) {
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
    if (const auto s = seed_depth(rig_, hist, opt_.triangulation, right_correction())) {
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
  if (!l.has_depth) return false;  // the common case: no lookups
  int n = 0;
  for (const auto& f : window_) {
    const auto it = f->obs.find(l.id);
    if (it == f->obs.end()) continue;
    n += it->second.xn_right ? 2 : 1;
  }
  return landmark_usable(l, n);
}

std::vector<int> Estimator::observation_counts() const {
  // landmarks_ and every frame's observations are sorted by id: one merge per frame over the ids.
  std::vector<std::uint64_t> ids;
  ids.reserve(landmarks_.size());
  for (const auto& entry : landmarks_) ids.push_back(entry.first);
  std::vector<int> counts(ids.size(), 0);
  for (const auto& f : window_) {
    auto at = ids.begin();
    for (const auto& [id, o] : f->obs) {
      at = std::lower_bound(at, ids.end(), id);
      if (at == ids.end()) break;
      if (*at == id) counts[static_cast<std::size_t>(at - ids.begin())] += o.xn_right ? 2 : 1;
    }
  }
  return counts;
}

bool Estimator::landmark_usable(const Landmark& l, int observations) const {
  return l.has_depth && l.rho > 0.0 && frame_by_id(l.anchor) &&
         observations >= opt_.window.min_observations;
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
    if (window_.size() >= 3) {  // the smooth-motion factor that touches the oldest frame
      if (auto cost = smooth_motion(old, next, *window_[2])) {
        owned.push_back(std::move(cost));
        m.add(owned.back().get(), nullptr, {old.pose, next.pose, window_[2]->pose});
      }
    }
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
        bool found = b == right_correction_->data();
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
    gauge_v_ = window_[1]->v();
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
  const auto counts = observation_counts();
  std::size_t k = 0;
  for (auto it = landmarks_.begin(); it != landmarks_.end(); ++k) {
    if (counts[k] > 0) {
      ++it;
      continue;
    }
    if (it->second.has_depth && frame_by_id(it->second.anchor) && it->second.total_obs >= 3) {
      archive_.push_back({it->first, landmark_world(it->second), it->second.total_obs});
    }
    it = landmarks_.erase(it);
  }
}

}  // namespace aquaev::backend
