#include "aquaev/sim/ideal_tracks.hpp"

#include "aquaev/core/error.hpp"

namespace aquaev::sim {

IdealTracker::IdealTracker(const Simulator& simulator, IdealTrackOptions options)
    : sim_(simulator), opt_(options), rng_(options.seed) {
  if (opt_.features < 1 || opt_.pixel_noise_px < 0.0 || opt_.min_track_frames < 1 ||
      opt_.max_track_frames < opt_.min_track_frames || opt_.border_px < 0.0) {
    throw InputError(
        "ideal tracks: invalid options (features >= 1, noise >= 0, "
        "1 <= min_track_frames <= max_track_frames, border >= 0)");
  }
}

FrameTracks IdealTracker::track(TimeNs t_ns) {
  const StereoRig& rig = sim_.rig();
  const Eigen::Isometry3d T_cl_w = sim_.T_w_c(0, t_ns).inverse();
  const Eigen::Isometry3d T_cr_w = sim_.T_w_c(1, t_ns).inverse();
  // A normal distribution needs a positive deviation; without noise it is never drawn from.
  std::normal_distribution<double> noise(0.0,
                                         opt_.pixel_noise_px > 0.0 ? opt_.pixel_noise_px : 1.0);
  const auto noisy = [&](const Eigen::Vector2d& uv) {
    return opt_.pixel_noise_px > 0.0 ? Eigen::Vector2d(uv.x() + noise(rng_), uv.y() + noise(rng_))
                                     : uv;
  };
  FrameTracks out;
  out.t_ns = t_ns;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    Track& tr = it->second;
    Eigen::Vector2d uv;
    if (++tr.age > tr.life || !rig.left->project(T_cl_w * tr.p_w, uv) ||
        !rig.left->in_image(uv, opt_.border_px)) {
      it = tracks_.erase(it);
      continue;
    }
    FeatureObservation o;
    o.id = it->first;
    o.age = tr.age;
    o.uv_left = noisy(uv);
    if (!rig.left->undistort(o.uv_left, o.xn_left)) {
      it = tracks_.erase(it);
      continue;
    }
    Eigen::Vector2d uvr, xr;
    if (rig.right && rig.right->project(T_cr_w * tr.p_w, uvr) &&
        rig.right->in_image(uvr, opt_.border_px)) {
      uvr = noisy(uvr);
      if (rig.right->undistort(uvr, xr)) {
        o.uv_right = uvr;
        o.xn_right = xr;
      }
    }
    out.features.push_back(o);
    ++it;
  }
  // New tracks at random pixels of the left image.
  const double b = opt_.border_px;
  std::uniform_real_distribution<double> ux(b, rig.left->width() - 1 - b);
  std::uniform_real_distribution<double> uy(b, rig.left->height() - 1 - b);
  std::uniform_int_distribution<int> life(opt_.min_track_frames, opt_.max_track_frames);
  for (int attempts = 0;
       static_cast<int>(tracks_.size()) < opt_.features && attempts < 20 * opt_.features;
       ++attempts) {
    const Eigen::Vector2d uv(ux(rng_), uy(rng_));
    const auto p_w = sim_.floor_point(0, t_ns, uv);
    if (!p_w) continue;
    tracks_.emplace(next_id_++, Track{*p_w, 0, life(rng_)});
  }
  return out;
}

}  // namespace aquaev::sim
