#pragma once
/// \file Options of the running system itself (the `pipeline` section of the configuration).

#include "aquaev/core/params.hpp"

namespace aquaev::pipeline {

/// How packets become frames and how reproducible a run is.
struct PipelineOptions {
  /// Serial (reproducible) mode: the online tau search runs inline instead of on its worker
  /// thread and the back end's wall-clock solve budget is lifted, so the same input gives the
  /// same trajectory. Off by default (the real-time configuration).
  bool serial = false;
  /// Frames need at least this many events in the left camera since the previous frame; packets
  /// with fewer still update the time surfaces (no event is ever dropped) but skip tracking.
  int min_events_per_frame = 200;
  /// Frame rate from the image motion (docs/pipeline.md, "Frame rate"): once tracking, a packet
  /// becomes a frame only when the image has moved about frame_min_flow_px [px] since the last
  /// frame, predicted from the fastest of the tracks' last median flow, the surface's normal
  /// edge speed and, with an IMU, the rotational flow of the gyro (focal length x |omega|); and
  /// at least every frame_max_interval_s [s]. Every packet is a frame while the speed is unknown
  /// or the estimator is not tracking. Packets in between still update the surfaces, the image
  /// speed and tau; only tracking and the estimator wait. 0 = every packet (the paper's fixed
  /// rate).
  double frame_min_flow_px = 3.0;
  double frame_max_interval_s = 0.1;
  /// true: dual-stage adaptive tau (BO, then online search); false: tau fixed at
  /// representation.tau.tau_init_ms (the fixed-tau baselines of the paper's Table I).
  bool adaptive_tau = true;
  /// Evaluate M(tau) on every frame's left surface for diagnostics.csv (about 0.1 ms a frame).
  bool metric_every_frame = true;
  /// When the estimator loses track, run stage 1 (BO) again before it re-initialises, as at the
  /// start; false: keep the last tau frozen until tracking resumes.
  bool bayes_opt_on_reinit = true;
  /// Image speed for the tau rule `bounded` and the denoiser: the left surface's median normal
  /// edge speed (representation::TimeSurface::normal_speed) over pixels whose neighbours fired
  /// within image_speed_window_ms [ms], every image_speed_step-th pixel, unknown below
  /// image_speed_min_samples qualifying pixels.
  double image_speed_window_ms = 300.0;
  /// Sparse surfaces (dim or turbid water, weak texture; docs/pipeline.md, "Sparse surfaces"):
  /// too few 3x3 blocks fill within image_speed_window_ms for a speed, an unknown speed counts as
  /// still, and a vehicle resuming after a stop, or cruising, was held for seconds. With the IMU,
  /// a hold ends when windows of 2x, 4x ... image_speed_window_ms up to
  /// image_speed_max_window_ms [ms] over the events since the hold began show motion
  /// (>= still_speed_px_s) *and* the IMU shows a change of motion (imu_change_window_s,
  /// imu_change_chi2): drifting caustics show motion to the camera at a stop too, but the IMU
  /// is steady there. The longer windows then give the speed until the normal one does again or
  /// they show a stop. Without an IMU, or below 2 x image_speed_window_ms, it is off.
  /// **Off by default (0)**: it helped on the development seeds (1200 ms: IMU p90 8.80 -> 5.00 %
  /// and 6.68 -> 5.58 %) but not on the held-out ones (16000-16009 max 2.90 -> 3.34 %,
  /// 17000-17005 max 8.98 -> 14.24 %), and the randomised sets decide.
  double image_speed_max_window_ms = 0.0;
  /// The IMU change test (pipeline::ImuChangeTest): two consecutive windows of
  /// imu_change_window_s [s]; their mean angular rates or mean specific forces differ by more
  /// than the calibrated white noise allows when the chi-square(3) statistic exceeds
  /// imu_change_chi2 (16.27: 99.9 %). It can confirm a change of motion, never rest (a steady
  /// glide reads as steady).
  double imu_change_window_s = 0.25;
  double imu_change_chi2 = 16.27;
  int image_speed_step = 2;
  int image_speed_min_samples = 50;
  /// Standstill (docs/pipeline.md, "Holding still"): while the image speed is below
  /// still_speed_px_s (or unknown: too few moving edges to measure) and the last frame was
  /// tracked, every packet becomes a frame whose tracks are the last frame's, unchanged: an event
  /// camera sees nothing when nothing moves, so the surface fades and re-tracking it would lose
  /// every feature. The back end then sees zero image motion (with the IMU: a zero-velocity
  /// constraint that also observes the biases). false: packets without enough events are skipped
  /// and a long stop ends in a re-initialisation (the behaviour before).
  bool hold_when_still = true;
  double still_speed_px_s = 4.0;
  /// A hold also starts when the tracks' median frame-to-frame flow is below still_speed_px_s
  /// (with at least 8 tracks). The surface's normal speed averages over image_speed_window_ms
  /// and lags a stop by about that much, while the slowing surface fades and the tracks on it
  /// are lost (docs/pipeline.md, "Holding still"). A hold ends on the normal speed measured over
  /// the events since the hold began only (at most image_speed_window_ms), so the lag cannot end
  /// it either. false (default): holds start and end on the normal speed over the whole window.
  /// Off because the randomised sets said so (docs/pipeline.md, "Holding still"): it fixed the
  /// stop it was made for, but on the fresh seeds 8000-8029 it gave more re-initialisations
  /// (IMU 5 -> 7, events only 52 -> 75) and one IMU run of 314 % of the path; on a sparse
  /// surface KLT tracks stand still while the image moves, and those holds are wrong.
  bool still_from_tracks = false;
  /// Landmarks that left the estimator's window are kept for the map (map.ply) up to this many;
  /// beyond it the oldest are dropped and counted (summary.json map_points_dropped). `aquaev run`
  /// streams them to disk as they come, so this bounds only what a caller leaves undrained
  /// (Odometry::take_archived_map_points). 0 = unbounded. 50000 points are about 2 MB.
  int map_archive_max_points = 50000;

  template <class V>
  void visit(V& v) {
    v("serial", serial);
    v("min_events_per_frame", min_events_per_frame, params::non_negative());
    v("frame_min_flow_px", frame_min_flow_px, params::non_negative());
    v("frame_max_interval_s", frame_max_interval_s, params::positive());
    v("adaptive_tau", adaptive_tau);
    v("metric_every_frame", metric_every_frame);
    v("bayes_opt_on_reinit", bayes_opt_on_reinit);
    v("image_speed_window_ms", image_speed_window_ms, params::positive());
    v("image_speed_max_window_ms", image_speed_max_window_ms, params::non_negative());
    v("imu_change_window_s", imu_change_window_s, params::positive());
    v("imu_change_chi2", imu_change_chi2, params::positive());
    v("image_speed_step", image_speed_step, params::in(1, 16));
    v("image_speed_min_samples", image_speed_min_samples, params::at_least(1));
    v("hold_when_still", hold_when_still);
    v("still_speed_px_s", still_speed_px_s, params::non_negative());
    v("still_from_tracks", still_from_tracks);
    v("map_archive_max_points", map_archive_max_points, params::non_negative());
  }
  friend bool operator==(const PipelineOptions&, const PipelineOptions&) = default;
};

}  // namespace aquaev::pipeline
