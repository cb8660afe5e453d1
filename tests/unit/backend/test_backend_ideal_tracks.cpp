// The back end on the simulator's ground-truth tracks (sim::IdealTracker): exact without noise,
// and within a regression bound with 0.3 px of white noise (figures: docs/backend.md).
#include <cstdio>

#include <gtest/gtest.h>

#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/ideal_run.hpp"

using namespace aquaev;

namespace {

sim::IdealRunResult run(double noise_px, bool use_imu, bool motion_prior = true) {
  sim::Scenario sc = sim::load_scenario("smoke");
  sc.duration_s = 2.0;
  sim::IdealTrackOptions t;
  t.pixel_noise_px = noise_px;
  backend::BackendOptions opt;
  opt.use_imu = use_imu;
  opt.motion_prior.enabled = motion_prior;
  const auto r = sim::run_backend_on_ideal_tracks(sc, opt, t);
  std::printf("noise %.1f px imu %d: %d/%d poses, ATE %.5f m (%.2f %% of %.2f m)\n", noise_px,
              use_imu, r.poses, r.frames, r.ate_rmse_m, 100.0 * r.ate_rmse_m / r.path_m, r.path_m);
  return r;
}

}  // namespace

TEST(test_backend_ideal_tracks, StereoOnlyIsExactOnNoiseFreeTracks) {
  // The window alone is exact. The smooth-motion prior (on by default) is a model of the motion:
  // where smoke accelerates and turns it pulls a little against exact tracks (measured 0.26 mm,
  // 0.12 % of the 0.21 m path), the price of smoothing real tracks (docs/backend.md).
  const sim::IdealRunResult r = run(0.0, false, false);
  EXPECT_EQ(r.reinitialisations, 0);
  EXPECT_GE(r.poses, r.frames - 1);
  EXPECT_LT(r.ate_rmse_m, 1e-4);
  const sim::IdealRunResult p = run(0.0, false, true);
  EXPECT_EQ(p.reinitialisations, 0);
  EXPECT_LT(p.ate_rmse_m, 0.01 * p.path_m);
}

TEST(test_backend_ideal_tracks, StaysAccurateWithPixelNoise) {
  for (const bool imu : {false, true}) {
    const sim::IdealRunResult r = run(0.3, imu);
    EXPECT_EQ(r.reinitialisations, 0);
    EXPECT_GT(r.poses, r.frames / 3);  // with the IMU, poses start at the alignment
    EXPECT_LT(r.ate_rmse_m, 0.015 * r.path_m) << "imu " << imu;  // measured 0.97 % / 0.36 % (2 s)
  }
}

TEST(test_backend_ideal_tracks, SmoothMotionPriorBoundedOnNoisyIdealTracks) {
  // Events only, 1 px of white noise on every track. The smooth-motion prior (MotionPriorOptions)
  // is for the correlated errors of time-surface tracks (SmokeData.StereoOnlySmoothMotionPrior-
  // Helps); on white noise it has little to remove and smoke turns, so it may cost a little but
  // no more than a tenth (measured 6.67 -> 6.48 mm with the default, 6.94 with acc_sigma 0.1;
  // docs/backend.md).
  const sim::IdealRunResult off = run(1.0, false, false);
  const sim::IdealRunResult on = run(1.0, false, true);
  EXPECT_EQ(on.reinitialisations, 0);
  EXPECT_LT(on.ate_rmse_m, 1.1 * off.ate_rmse_m);
  EXPECT_NE(on.ate_rmse_m, off.ate_rmse_m);  // the prior is in the solve
}
