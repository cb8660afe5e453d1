/// A re-initialisation in the running system: tracking is lost after a gap in the smoke
/// scenario's events, the estimator re-initialises and continues, and with
/// `pipeline.bayes_opt_on_reinit` stage 1 (BO) runs again before it does.

#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "aquaev/pipeline/odometry.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev {
namespace {

struct Outcome {
  int bayes_opt_runs = 0;
  int reinitialisations = 0;
  int tracking_after_gap = 0;
};

/// Smoke with no events in (1.0 s, 1.8 s]: the camera goes on moving while the sensor is blind
/// (about 9 cm, 20-30 px), so no track survives the gap and the estimator must re-initialise.
std::vector<StereoEventPacket> packets_with_gap(StereoRig& rig) {
  sim::Simulator sim(sim::load_scenario("smoke"));
  rig = sim.rig();
  std::vector<StereoEventPacket> out;
  while (auto p = sim.next_packet()) {
    const double t = static_cast<double>(p->t_ref_ns - sim.start_ns()) * 1e-9;
    if (t > 1.0 && t <= 1.8) {
      p->left.clear();
      p->right.clear();
    }
    out.push_back(std::move(*p));
  }
  return out;
}

Outcome run(const std::vector<StereoEventPacket>& packets, const StereoRig& rig, bool rerun_bo) {
  pipeline::Config config;
  config.pipeline.serial = true;
  config.pipeline.bayes_opt_on_reinit = rerun_bo;
  config.backend.use_imu = false;  // tracking resumes at once, no alignment to wait for
  // Every packet a frame (the fixed rate): at the default frame rate from the image motion
  // (pipeline.frame_min_flow_px) the standstill hold bridges this gap and the tracks resume after
  // it without a re-initialisation, so the loss this test needs no longer happens there.
  config.pipeline.frame_min_flow_px = 0.0;
  pipeline::Odometry odometry(config, rig);
  Outcome o;
  bool lost = false;
  for (const auto& p : packets) {
    const auto f = odometry.process(p);
    o.bayes_opt_runs += f.bo_ms > 0.0 ? 1 : 0;
    if (!f.tracked) continue;
    lost = lost || f.backend.state == backend::TrackingState::kLost;
    o.reinitialisations = f.backend.reinitialisations;
    if (lost && f.backend.state == backend::TrackingState::kTracking) ++o.tracking_after_gap;
  }
  return o;
}

TEST(test_e2e_reinit, BayesOptRunsAgainBeforeTheReinitialisation) {
  StereoRig rig;
  const auto packets = packets_with_gap(rig);
  const Outcome on = run(packets, rig, true);
  EXPECT_GE(on.reinitialisations, 1);
  EXPECT_EQ(on.bayes_opt_runs, 1 + on.reinitialisations);
  EXPECT_GT(on.tracking_after_gap, 30) << "tracking must resume after the gap";
  const Outcome off = run(packets, rig, false);
  std::printf("on: bo %d reinit %d tracking after %d; off: bo %d reinit %d tracking after %d\n",
              on.bayes_opt_runs, on.reinitialisations, on.tracking_after_gap, off.bayes_opt_runs,
              off.reinitialisations, off.tracking_after_gap);
  EXPECT_GE(off.reinitialisations, 1);
  EXPECT_EQ(off.bayes_opt_runs, 1);
  EXPECT_GT(off.tracking_after_gap, 30);
}

}  // namespace
}  // namespace aquaev
