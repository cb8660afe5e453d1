#pragma once
/// \file Options of live operation (the `live` section of the configuration): how the queue
/// between the arriving messages and the pipeline behaves when processing falls behind. Used by
/// the ROS node (docs/ros.md); `aquaev run` pulls its input and never needs them.

#include <cstdint>

#include "aquaev/core/params.hpp"

namespace aquaev::pipeline {

/// The overload policy: events are never dropped; waiting packets are merged into one larger
/// packet, and the events held are bounded.
struct LiveOptions {
  /// When more packets than this wait for the pipeline, the next frame takes all of them as one
  /// merged packet (every event, every IMU sample), so the pipeline catches up in one step.
  int max_waiting_packets = 1;
  /// Events (both cameras) the queue may hold. Beyond it the waiting packets are merged and
  /// reduced to the newest event per pixel and polarity: exactly what the time surfaces keep of
  /// them, so the merged frame renders the same surfaces. Bounds the memory at about 16 bytes
  /// per event (64 MB by default) plus the IMU samples.
  std::int64_t max_queued_events = 4'000'000;
  /// Replaces input.max_lookahead_ms live: how far (data time) one stream may run ahead of a
  /// lagging one before packets are cut without it (its late events are then dropped and
  /// counted). Offline it only covers a stalled stream in a file; live it must also cover the
  /// transport skew between topics, which grows with a busy machine and with the playback rate
  /// (a skew of s ms wall is rate x s ms of data). Costs memory (this much data held), not latency.
  double max_lookahead_ms = 2000.0;
  /// Live, one frame's back-end solves may take at most this many packet periods
  /// (1 / input.packet_rate_hz) of wall time together: backend.solver.max_solve_time_s becomes
  /// the smaller of the two (docs/ros.md, latency). A window solve cut short continues from its
  /// state at the next keyframe. 0: backend.solver.max_solve_time_s as configured.
  double solve_budget_periods = 1.0;

  template <class V>
  void visit(V& v) {
    v("max_waiting_packets", max_waiting_packets, params::positive());
    v("max_queued_events", max_queued_events, params::positive());
    v("max_lookahead_ms", max_lookahead_ms, params::positive());
    v("solve_budget_periods", solve_budget_periods, params::non_negative());
  }
  friend bool operator==(const LiveOptions&, const LiveOptions&) = default;
};

}  // namespace aquaev::pipeline
