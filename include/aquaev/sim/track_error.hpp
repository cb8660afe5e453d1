#pragma once
/// \file The front end's tracks against the simulator's ground truth: the measurement behind the
/// drift tables of docs/frontend.md (`aquaev bench tracks`). Time surfaces are rendered at a
/// fixed tau, so the figures describe the tracker, not the tau controller.

#include <vector>

#include "aquaev/frontend/options.hpp"
#include "aquaev/representation/options.hpp"
#include "aquaev/sim/scenario.hpp"

namespace aquaev::sim {

struct TrackErrorOptions {
  double tau_ms = 20.0;             ///< fixed decay of the rendered time surfaces
  int min_events_per_frame = 200;   ///< sparser packets only update the surfaces
  int age_bin_frames = 10;          ///< width of the error-by-age bins
  int max_age_frames = 100;         ///< older tracks go into the last bin
  double min_flow_px = 0.2;         ///< frame-to-frame pairs with less true flow are skipped
  int long_track_frames = 40;       ///< age from which a track counts as long
  double long_track_min_px = 20.0;  ///< long tracks must have moved this far (true motion)
  double stereo_outlier_px = 2.0;   ///< stereo matches further than this from the truth
  /// Event denoising before the surfaces, as in the pipeline (representation.denoise).
  representation::DenoiseOptions denoise;
};

struct AgeBin {
  int age_from = 0;
  int age_to = 0;       ///< frames, inclusive; -1 for the last bin (this age and older)
  double rms_px = 0.0;  ///< RMS distance to where the track's first point projects
  long n = 0;
};

struct TrackErrorReport {
  int frames = 0;
  /// Frame-to-frame: observed flow along the true flow divided by the true flow (1 = unbiased).
  double flow_ratio = 0.0;
  long flow_pairs = 0;
  /// Tracks at least long_track_frames old: observed displacement since the first observation
  /// along the true one, divided by the true one.
  double long_track_ratio = 0.0;
  long long_tracks = 0;
  std::vector<AgeBin> by_age;
  double stereo_rms_px = 0.0;  ///< right match against the true right projection
  long stereo_n = 0, stereo_outliers = 0;
  /// The tracker's counters summed over all frames: where tracks end.
  long entering = 0, klt_failed = 0, fb_rejected = 0, static_rejected = 0, ransac_rejected = 0,
       thinned = 0, detected = 0;
};

/// Simulates `scenario`, renders both time surfaces per packet, runs the front end and compares
/// each track with the projection of the floor point its first observation saw.
TrackErrorReport measure_track_error(const Scenario& scenario,
                                     const frontend::FrontendOptions& frontend,
                                     const representation::TimeSurfaceOptions& surface,
                                     const TrackErrorOptions& options);

}  // namespace aquaev::sim
