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
  /// true: dual-stage adaptive tau (BO, then online search); false: tau fixed at
  /// representation.tau.tau_init_ms (the fixed-tau baselines of the paper's Table I).
  bool adaptive_tau = true;
  /// Evaluate M(tau) on every frame's left surface for diagnostics.csv (about 0.1 ms a frame).
  bool metric_every_frame = true;
  /// When the estimator loses track, run stage 1 (BO) again before it re-initialises, as at the
  /// start; false: keep the last tau frozen until tracking resumes.
  bool bayes_opt_on_reinit = true;

  template <class V>
  void visit(V& v) {
    v("serial", serial);
    v("min_events_per_frame", min_events_per_frame, params::non_negative());
    v("adaptive_tau", adaptive_tau);
    v("metric_every_frame", metric_every_frame);
    v("bayes_opt_on_reinit", bayes_opt_on_reinit);
  }
  friend bool operator==(const PipelineOptions&, const PipelineOptions&) = default;
};

}  // namespace aquaev::pipeline
