#include "aquaev/sim/track_error.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <opencv2/core.hpp>

#include "aquaev/core/error.hpp"
#include "aquaev/frontend/frontend.hpp"
#include "aquaev/representation/event_filter.hpp"
#include "aquaev/representation/time_surface.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev::sim {

TrackErrorReport measure_track_error(const Scenario& scenario,
                                     const frontend::FrontendOptions& frontend_options,
                                     const representation::TimeSurfaceOptions& surface,
                                     const TrackErrorOptions& o) {
  if (!(o.tau_ms > 0.0) || o.age_bin_frames < 1 || o.max_age_frames < o.age_bin_frames) {
    throw InputError("track error: tau_ms > 0 and 1 <= age_bin_frames <= max_age_frames needed");
  }
  Simulator sim(scenario);
  const StereoRig& rig = sim.rig();
  if (!rig.right) throw InputError("track error: the scenario has no right camera");
  frontend::Frontend fe(frontend_options, rig);
  representation::TimeSurface ts_l(rig.left->width(), rig.left->height(), surface);
  representation::TimeSurface ts_r(rig.right->width(), rig.right->height(), surface);
  representation::EventFilter filter_l(rig.left->width(), rig.left->height(), o.denoise);
  representation::EventFilter filter_r(rig.right->width(), rig.right->height(), o.denoise);
  EventArray kept_l, kept_r;
  cv::Mat img_l, img_r;

  struct First {
    Eigen::Vector3d p_w;
    Eigen::Vector2d uv;
  };
  std::map<std::uint64_t, First> first;  // floor point and pixel of each track's first sighting
  std::map<std::uint64_t, Eigen::Vector2d> prev_uv;
  TimeNs prev_t = 0;
  const int n_bins = o.max_age_frames / o.age_bin_frames;
  std::vector<double> bin_sq(static_cast<std::size_t>(n_bins), 0.0);
  std::vector<long> bin_n(static_cast<std::size_t>(n_bins), 0);
  double flow_obs = 0.0, flow_true = 0.0, long_ratio = 0.0, stereo_sq = 0.0;
  TrackErrorReport r;
  while (auto p = sim.next_packet()) {
    kept_l.clear();
    kept_r.clear();
    filter_l.filter(p->left, kept_l);
    filter_r.filter(p->right, kept_r);
    ts_l.update(kept_l);
    ts_r.update(kept_r);
    if (static_cast<int>(kept_l.size()) < o.min_events_per_frame) continue;
    const TimeNs t = p->t_ref_ns;
    ts_l.render(t, o.tau_ms, img_l);
    ts_r.render(t, o.tau_ms, img_r);
    const FrameTracks tracks = fe.process(t, img_l, img_r);
    ++r.frames;
    const auto& ts = fe.stats().tracker;
    r.entering += ts.previous;
    r.klt_failed += ts.klt_failed;
    r.fb_rejected += ts.fb_rejected;
    r.static_rejected += ts.static_rejected;
    r.ransac_rejected += ts.ransac_rejected;
    r.thinned += ts.thinned;
    r.detected += ts.detected;
    const Eigen::Isometry3d T_cl_w = sim.T_w_c(0, t).inverse();
    const Eigen::Isometry3d T_cr_w = sim.T_w_c(1, t).inverse();
    std::map<std::uint64_t, Eigen::Vector2d> cur_uv;
    for (const auto& f : tracks.features) {
      cur_uv[f.id] = f.uv_left;
      // Frame to frame: where the floor point under the previous pixel moved to.
      if (const auto it = prev_uv.find(f.id); it != prev_uv.end()) {
        const auto p_w = sim.floor_point(0, prev_t, it->second);
        Eigen::Vector2d uv_true;
        if (p_w && rig.left->project(T_cl_w * *p_w, uv_true)) {
          const Eigen::Vector2d d_true = uv_true - it->second, d_obs = f.uv_left - it->second;
          if (d_true.norm() > o.min_flow_px) {
            flow_obs += d_obs.dot(d_true.normalized());
            flow_true += d_true.norm();
            ++r.flow_pairs;
          }
        }
      }
      // The floor point under the left pixel now: a new track's first sighting, and the truth
      // for its stereo match. Ray-cast at most once per feature.
      std::optional<std::optional<Eigen::Vector3d>> p_here;
      const auto floor_here = [&]() -> const std::optional<Eigen::Vector3d>& {
        if (!p_here) p_here = sim.floor_point(0, t, f.uv_left);
        return *p_here;
      };
      // Against the first sighting.
      auto it = first.find(f.id);
      if (it == first.end()) {
        const auto& p_w = floor_here();
        if (!p_w) continue;
        it = first.emplace(f.id, First{*p_w, f.uv_left}).first;
      }
      Eigen::Vector2d uv_true;
      if (!rig.left->project(T_cl_w * it->second.p_w, uv_true)) continue;
      const int bin = std::min(f.age / o.age_bin_frames, n_bins - 1);
      bin_sq[static_cast<std::size_t>(bin)] += (uv_true - f.uv_left).squaredNorm();
      ++bin_n[static_cast<std::size_t>(bin)];
      const Eigen::Vector2d d_true = uv_true - it->second.uv, d_obs = f.uv_left - it->second.uv;
      if (f.age >= o.long_track_frames && d_true.norm() > o.long_track_min_px) {
        long_ratio += d_obs.dot(d_true) / d_true.squaredNorm();
        ++r.long_tracks;
      }
      // Stereo: the true right pixel of the floor point under the left pixel.
      if (f.uv_right) {
        const auto& p_w = floor_here();
        Eigen::Vector2d uv_r;
        if (p_w && rig.right->project(T_cr_w * *p_w, uv_r)) {
          const double e = (uv_r - *f.uv_right).norm();
          stereo_sq += e * e;
          ++r.stereo_n;
          r.stereo_outliers += e > o.stereo_outlier_px ? 1 : 0;
        }
      }
    }
    prev_uv = std::move(cur_uv);
    prev_t = t;
  }
  r.flow_ratio = flow_true > 0.0 ? flow_obs / flow_true : 0.0;
  r.long_track_ratio = r.long_tracks > 0 ? long_ratio / static_cast<double>(r.long_tracks) : 0.0;
  r.stereo_rms_px = r.stereo_n > 0 ? std::sqrt(stereo_sq / static_cast<double>(r.stereo_n)) : 0.0;
  for (int b = 0; b < n_bins; ++b) {
    const auto k = static_cast<std::size_t>(b);
    AgeBin bin;
    bin.age_from = b * o.age_bin_frames;
    bin.age_to = b == n_bins - 1 ? -1 : (b + 1) * o.age_bin_frames - 1;  // -1: and older
    bin.n = bin_n[k];
    bin.rms_px = bin_n[k] > 0 ? std::sqrt(bin_sq[k] / static_cast<double>(bin_n[k])) : 0.0;
    r.by_age.push_back(bin);
  }
  return r;
}

}  // namespace aquaev::sim
