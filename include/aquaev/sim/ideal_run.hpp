#pragma once
/// \file The back end alone on a scenario's ideal tracks (sim::IdealTracker) with the simulated
/// IMU: what `aquaev bench backend` and test_backend_ideal_tracks measure.

#include "aquaev/backend/options.hpp"
#include "aquaev/sim/ideal_tracks.hpp"
#include "aquaev/sim/scenario.hpp"

namespace aquaev::sim {

struct IdealRunResult {
  double ate_rmse_m = 0.0;  ///< SE(3)-aligned, over the frames with a valid pose
  double path_m = 0.0;      ///< ground-truth path length over all frames
  int poses = 0, frames = 0, reinitialisations = 0;
};

/// Simulates `scenario` (events are generated but unused), feeds the estimator the ideal tracks
/// of every packet and returns the ATE against the simulator's poses.
IdealRunResult run_backend_on_ideal_tracks(const Scenario& scenario,
                                           const backend::BackendOptions& options,
                                           const IdealTrackOptions& tracks);

}  // namespace aquaev::sim
