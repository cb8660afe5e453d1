#include "aquaev/pipeline/odometry.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "aquaev/core/time.hpp"

namespace aquaev::pipeline {

namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

const char* stage_name(representation::TauStage s) {
  switch (s) {
    case representation::TauStage::kBayesOpt:
      return "bayes_opt";
    case representation::TauStage::kFrozen:
      return "frozen";
    case representation::TauStage::kOnline:
      return "online";
  }
  return "unknown";
}

int right_width(const StereoRig& rig) { return rig.right ? rig.right->width() : 1; }
int right_height(const StereoRig& rig) { return rig.right ? rig.right->height() : 1; }

}  // namespace

Config effective_config(Config config) {
  // Options that are valid one by one but contradict each other fail here, before any data.
  representation::validate(config.representation);
  if (config.pipeline.serial) {
    config.representation.tau.online.threaded = false;
    config.backend.solver.max_solve_time_s = std::numeric_limits<double>::max() / 4;
  }
  return config;
}

Odometry::Odometry(const Config& config, const StereoRig& rig)
    : config_(effective_config(config)),
      rig_(rig),
      filter_left_(rig.left->width(), rig.left->height(), config_.representation.denoise),
      filter_right_(right_width(rig), right_height(rig), config_.representation.denoise),
      ts_left_(rig.left->width(), rig.left->height(), config_.representation.time_surface),
      ts_right_(right_width(rig), right_height(rig), config_.representation.time_surface),
      tau_(std::make_unique<representation::TauController>(config_.representation.tau,
                                                           config_.representation.metric)),
      metric_(config_.representation.metric),
      frontend_(config_.frontend, rig),
      estimator_(rig, config_.backend),
      archive_(static_cast<std::size_t>(config_.pipeline.map_archive_max_points)),
      imu_change_(rig.imu.scaled(config_.backend.imu.noise_scale),
                  config_.pipeline.imu_change_window_s, config_.pipeline.imu_change_chi2) {
  // Fixed-tau mode (the ablation baselines): no stage 1, no stage 2.
  if (!config_.pipeline.adaptive_tau) tau_->freeze();
}

Odometry::~Odometry() = default;

FrameOutput Odometry::process(const StereoEventPacket& packet) {
  const auto start = std::chrono::steady_clock::now();
  FrameOutput out;
  out.t_ns = packet.t_ref_ns;
  out.metric = std::numeric_limits<double>::quiet_NaN();
  // A packet that does not become a frame reports where the estimator stands (a frame replaces
  // this with its own output).
  out.backend.state = estimator_.state();
  out.backend.reinitialisations = estimator_.stats().reinitialisations;
  integrate_events(packet, out);
  out.events_ms = elapsed_ms(start);
  const auto t_speed = std::chrono::steady_clock::now();
  measure_image_speed(packet.t_ref_ns);
  out.speed_ms = elapsed_ms(t_speed);
  const bool tau_ready = choose_tau(packet.t_ref_ns, out);
  const bool hold = tau_ready && holding_still();
  if (hold) {
    // The still decisions use the events since the hold began until a tracked frame after it
    // gives a tracks' speed again (the first one's flow spans the hold).
    if (hold_since_ns_ < 0) {
      hold_since_ns_ = packet.t_ref_ns;
      const double still = config_.pipeline.still_speed_px_s;
      // Measured by what started the hold: the tracks' flow only when it may start one.
      hold_measured_ = (config_.pipeline.still_from_tracks && track_speed_px_s_ >= 0.0 &&
                        track_speed_px_s_ < still) ||
                       (image_speed_px_s_ >= 0.0 && image_speed_px_s_ < still);
    }
    track_speed_px_s_ = -1.0;
    last_track_ns_ = -1;
    // Nothing moves: the last tracks, unchanged, at this time. The surfaces keep integrating
    // every event; once the image moves again the tracks are searched from the richest recent
    // tracked image (TrackerOptions::resume_span), the last one having faded with the stop.
    out.still = true;
    resume_pending_ = true;
    tracks_.t_ns = packet.t_ref_ns;
    tracks_.held = true;
    tracks_.still_measured = hold_measured_;
    out.features = static_cast<int>(tracks_.features.size());
    out.stereo_matches = tracks_.stereo_count();
    estimate(out);
    update_tau_stage(out);
  } else if (tau_ready && events_since_frame_ >= config_.pipeline.min_events_per_frame &&
             frame_due(packet.t_ref_ns)) {
    render_time_surfaces(packet.t_ref_ns, out.tau_ms, out);
    track(packet.t_ref_ns, out);
    estimate(out);
    update_tau_stage(out);
    events_since_frame_ = 0;
  }
  out.total_ms = elapsed_ms(start);
  return out;
}

bool Odometry::holding_still() const {
  const auto& o = config_.pipeline;
  // Unknown speed (too few moving edges to measure) counts as still once a speed has been
  // measured: it is what a stop looks like when the surface has faded, and re-tracking a faded
  // surface loses every feature. Before the first measurement (the surface has less than
  // image_speed_window_ms of history) it says nothing.
  if (!o.hold_when_still || !last_frame_tracking_ || tracks_.features.empty()) return false;
  if (o.still_from_tracks) {
    // In a hold (and on the first tracked frame after it) the events since it began decide;
    // otherwise slow tracks start a hold, and so does the rule below.
    if (track_speed_px_s_ < 0.0 && hold_since_ns_ >= 0)
      return hold_speed_px_s_ < o.still_speed_px_s;
    if (track_speed_px_s_ >= 0.0 && track_speed_px_s_ < o.still_speed_px_s) return true;
  }
  if (image_speed_px_s_ < 0.0 && !speed_measured_) return false;
  return image_speed_px_s_ < o.still_speed_px_s;
}

bool Odometry::frame_due(TimeNs t_ref_ns) const {
  const auto& o = config_.pipeline;
  if (o.frame_min_flow_px <= 0.0 || !last_frame_tracking_ || last_track_ns_ < 0) return true;
  const double dt_s = to_seconds(t_ref_ns - last_track_ns_);
  if (dt_s >= o.frame_max_interval_s) return true;
  // The fastest known measure: the normal speed underestimates the flow of edges moving along
  // themselves, the tracks' flow is one frame old, the gyro knows turns at once.
  const double speed = std::max({image_speed_px_s_, track_speed_px_s_, gyro_flow_px_s_});
  if (speed < 0.0) return true;
  return speed * dt_s >= o.frame_min_flow_px;
}

void Odometry::measure_image_speed(TimeNs t_ref_ns) {
  // From the left surface's stamps (independent of tau and of the tracker); see
  // TimeSurface::normal_speed. Unknown (-1) when nothing measurable moves.
  const auto& o = config_.pipeline;
  const auto v = ts_left_.normal_speed(t_ref_ns, o.image_speed_window_ms, o.image_speed_step,
                                       o.image_speed_min_samples);
  image_speed_px_s_ = v ? v->median_px_s : -1.0;
  if (v) {
    sparse_motion_ = false;
  } else if (config_.backend.use_imu &&
             o.image_speed_max_window_ms >= 2.0 * o.image_speed_window_ms) {
    // A sparse surface: too few blocks fill within the window, and an unknown speed reads as
    // still. A hold that began on it ends when the events since it began show motion over a
    // longer window and the IMU confirms that the motion changed (drifting caustics show motion
    // at a stop too); the longer windows then measure the speed until the normal one does again
    // or they show a stop (docs/pipeline.md, "Sparse surfaces").
    const double first = 2.0 * o.image_speed_window_ms;
    double longest = o.image_speed_max_window_ms;
    const bool in_hold = hold_since_ns_ >= 0;
    if (!sparse_motion_ && in_hold)
      longest = std::min(longest, to_seconds(t_ref_ns - hold_since_ns_) * 1e3);
    if (sparse_motion_ || (in_hold && longest >= first && imu_change_.changed().value_or(false))) {
      const auto w = ts_left_.normal_speed_widening(t_ref_ns, first, longest, o.image_speed_step,
                                                    o.image_speed_min_samples);
      const double speed = w ? w->first.median_px_s : -1.0;
      sparse_motion_ = speed >= o.still_speed_px_s;
      if (sparse_motion_) image_speed_px_s_ = speed;
    }
  }
  speed_measured_ = speed_measured_ || v.has_value();
  hold_speed_px_s_ = -1.0;
  if (hold_since_ns_ >= 0 && o.still_from_tracks) {
    // During a hold only the events since it began count (the whole window lags a stop).
    const double since_ms = to_seconds(t_ref_ns - hold_since_ns_) * 1e3;
    if (since_ms >= o.image_speed_window_ms) {
      hold_speed_px_s_ = image_speed_px_s_;
    } else if (since_ms > 0.0) {
      const auto h =
          ts_left_.normal_speed(t_ref_ns, since_ms, o.image_speed_step, o.image_speed_min_samples);
      hold_speed_px_s_ = h ? h->median_px_s : -1.0;
    }
  }
}

void Odometry::integrate_events(const StereoEventPacket& packet, FrameOutput& out) {
  if (t_first_ns_ < 0) t_first_ns_ = packet.t_ref_ns;
  // Denoise, then update the surfaces with what is kept (only kept events count for a frame).
  kept_.clear();
  filter_left_.set_image_speed(image_speed_px_s_);
  filter_right_.set_image_speed(image_speed_px_s_);
  filter_left_.filter(packet.left, kept_);
  ts_left_.update(kept_);
  out.kept_left = static_cast<int>(kept_.size());
  kept_.clear();
  filter_right_.filter(packet.right, kept_);
  ts_right_.update(kept_);
  out.kept_right = static_cast<int>(kept_.size());
  imu_pending_.insert(imu_pending_.end(), packet.imu.begin(), packet.imu.end());
  if (config_.backend.use_imu) imu_change_.add(packet.imu);
  if (config_.backend.use_imu && !packet.imu.empty()) {
    double w = 0.0;
    for (const auto& m : packet.imu) w = std::max(w, m.gyro.norm());
    gyro_flow_px_s_ = rig_.left->fx() * w;
  }
  out.events_left = static_cast<int>(packet.left.size());
  out.events_right = static_cast<int>(packet.right.size());
  out.noise_rate_hz = filter_left_.state().noise_rate_hz;
  out.masked_pixels = filter_left_.state().masked_pixels;
  const int in = out.events_left + out.events_right;
  out.kept_fraction = in > 0 ? static_cast<double>(out.kept_left + out.kept_right) / in : 1.0;
  events_since_frame_ += out.kept_left;
}

bool Odometry::choose_tau(TimeNs t_ref_ns, FrameOutput& out) {
  // Stage 1 runs inside on_packet once the surface is populated (tracking waits for it); stage 2
  // hands rounds to the worker and never blocks here in threaded mode.
  const auto t0 = std::chrono::steady_clock::now();
  representation::TauContext context;
  context.residual_noise_hz = filter_left_.state().residual_noise_hz;
  context.image_speed_px_s = image_speed_px_s_;
  context.eta = config_.representation.metric.eta;
  tau_->set_context(context);
  const auto outcome = tau_->on_packet(ts_left_, t_ref_ns);
  out.tau_lo_ms = tau_->bounds().lo_ms;
  out.tau_hi_ms = tau_->bounds().hi_ms;
  out.image_speed_px_s = image_speed_px_s_;
  if (outcome == representation::PacketOutcome::kBayesOptDone) out.bo_ms = elapsed_ms(t0);
  if (outcome == representation::PacketOutcome::kApplied) out.search_ms = elapsed_ms(t0);
  out.tau_ms = tau_->tau_ms();
  const bool waiting = outcome == representation::PacketOutcome::kWaiting;
  out.tau_stage = waiting ? "waiting" : stage_name(tau_->stage());
  out.tau_ctrl_ms = elapsed_ms(t0);
  return !waiting;
}

void Odometry::render_time_surfaces(TimeNs t_ref_ns, double tau_ms, FrameOutput& out) {
  const auto start = std::chrono::steady_clock::now();
  ts_left_.render(t_ref_ns, tau_ms, ts_img_left_);
  if (rig_.right) ts_right_.render(t_ref_ns, tau_ms, ts_img_right_);
  const auto t_metric = std::chrono::steady_clock::now();
  if (config_.pipeline.metric_every_frame) out.metric = metric_.evaluate(ts_img_left_).m;
  if (config_.pipeline.metric_every_frame) out.metric_ms = elapsed_ms(t_metric);
  out.ts_ms = elapsed_ms(start);
}

void Odometry::track(TimeNs t_ref_ns, FrameOutput& out) {
  const auto start = std::chrono::steady_clock::now();
  tracks_ = frontend_.process(t_ref_ns, ts_img_left_, rig_.right ? ts_img_right_ : cv::Mat(),
                              resume_pending_);
  resume_pending_ = false;
  out.features = static_cast<int>(tracks_.features.size());
  out.stereo_matches = tracks_.stereo_count();
  out.prior_ms = frontend_.stats().stereo.prior_ms;
  // The tracks' own speed (PipelineOptions::still_from_tracks); 8: the RANSAC's minimum.
  const auto& ts = frontend_.stats().tracker;
  track_speed_px_s_ = -1.0;
  if (last_track_ns_ >= 0 && t_ref_ns > last_track_ns_ && ts.tracked >= 8) {
    track_speed_px_s_ = ts.median_flow_px / to_seconds(t_ref_ns - last_track_ns_);
    hold_since_ns_ = -1;
  }
  last_track_ns_ = t_ref_ns;
  out.epipolar_offset_px = frontend_.stats().stereo.epipolar_offset_px;
  out.frontend_ms = elapsed_ms(start);
}

void Odometry::estimate(FrameOutput& out) {
  const auto start = std::chrono::steady_clock::now();
  tracks_.image_speed_px_s = image_speed_px_s_;  // the back end's velocity check
  out.backend = estimator_.add_frame(tracks_, imu_pending_);
  imu_pending_.clear();
  out.tracked = true;
  last_frame_tracking_ =
      out.backend.pose_valid && out.backend.state == backend::TrackingState::kTracking;
  out.backend_ms = elapsed_ms(start);
  archive_.add(estimator_.take_archived_points());
}

void Odometry::update_tau_stage(const FrameOutput& out) {
  // Paper rule: tau stays frozen while the estimator (re-)initialises, then stage 2 takes over.
  // Bounded rule: never frozen (stage 1 hands over to stage 2 itself).
  const bool tracking = out.backend.state == backend::TrackingState::kTracking;
  if (!config_.pipeline.adaptive_tau) return;
  if (config_.representation.tau.rule == representation::TauRule::kBounded) {
    if (out.backend.state == backend::TrackingState::kLost && config_.pipeline.bayes_opt_on_reinit)
      tau_->reset();
    return;
  }
  if (tracking && tau_->stage() == representation::TauStage::kFrozen) tau_->start_online();
  if (out.backend.state == backend::TrackingState::kLost && config_.pipeline.bayes_opt_on_reinit) {
    tau_->reset();  // stage 1 runs on the next packet, before the re-initialisation
    return;
  }
  if (!tracking && tau_->stage() == representation::TauStage::kOnline) tau_->freeze();
}

std::vector<backend::MapPoint> Odometry::map_points() const {
  std::vector<backend::MapPoint> out(archive_.points().begin(), archive_.points().end());
  const auto current = estimator_.map_points();  // its archive is taken after every frame
  out.insert(out.end(), current.begin(), current.end());
  return out;
}

std::vector<backend::MapPoint> Odometry::take_archived_map_points() { return archive_.take(); }

const backend::EstimatorStats& Odometry::estimator_stats() const { return estimator_.stats(); }

}  // namespace aquaev::pipeline
