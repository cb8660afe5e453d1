// The front end against the simulator's ground truth (sim::measure_track_error): the smoke
// scenario's tracks follow the floor, and the reference refinement removes most of the
// frame-to-frame flow bias of KLT on time surfaces (figures: docs/frontend.md).
#include <cstdio>

#include <gtest/gtest.h>

#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/track_error.hpp"

using namespace aquaev;

namespace {

sim::TrackErrorReport measure(int reference_span) {
  sim::Scenario sc = sim::load_scenario("smoke");
  sc.duration_s = 1.5;
  frontend::FrontendOptions fe;
  fe.tracker.reference_span = reference_span;
  const auto r = sim::measure_track_error(sc, fe, {}, {});
  std::printf(
      "reference_span %d: %d frames, flow ratio %.3f (%ld pairs), stereo rms %.3f px, "
      "error age 0-9 %.3f px, 10-19 %.3f px\n",
      reference_span, r.frames, r.flow_ratio, r.flow_pairs, r.stereo_rms_px, r.by_age[0].rms_px,
      r.by_age[1].rms_px);
  return r;
}

}  // namespace

TEST(test_sim_track_error, TracksFollowTheFloorAndTheRefinementRemovesFlowBias) {
  const sim::TrackErrorReport on = measure(frontend::TrackerOptions{}.reference_span);
  ASSERT_GT(on.frames, 60);
  ASSERT_GT(on.flow_pairs, 1000);
  EXPECT_GT(on.flow_ratio, 0.9);
  EXPECT_LT(on.flow_ratio, 1.1);
  EXPECT_LT(on.stereo_rms_px, 1.0);
  EXPECT_LT(static_cast<double>(on.stereo_outliers), 0.05 * static_cast<double>(on.stereo_n));
  EXPECT_LT(on.by_age[0].rms_px, 1.5);
  const sim::TrackErrorReport off = measure(0);  // plain frame-to-frame KLT
  EXPECT_LT(off.flow_ratio, on.flow_ratio);
  EXPECT_GT(off.by_age[1].rms_px, on.by_age[1].rms_px);
}
