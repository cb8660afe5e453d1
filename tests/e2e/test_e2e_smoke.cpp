/// The whole system on the simulated `smoke` scenario: it must initialise, keep tracking to the end
/// without re-initialising, meet issue #7's ATE target with the IMU (under 2 % of the path), stay
/// within a regression bound without it (6.38 % now; the 2 % target is not met there), and
/// give the same trajectory twice in serial mode. The printed figures are the ones to compare.
///
/// Issue #7's target was set when poses started at the visual-inertial alignment, 1.17 s into
/// this 3 s sequence (1.24 % from there, bag run). Since issue #13 the levelled start reports a
/// pose from the first frame, and the bootstrap second is less accurate than what follows (bag
/// run: whole trajectory 2.33 %, from 1.17 s on 1.21 %; in memory here 2.22 % and 1.23 %;
/// docs/backend.md, "Issue #13"). So issue #7's target is
/// checked like for like, on the poses from kSteadyFromS on (aligned on their own), and the whole
/// trajectory, bootstrap included, has its own regression bound.

#include <algorithm>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "aquaev/eval/metrics.hpp"
#include "aquaev/pipeline/odometry.hpp"
#include "aquaev/pipeline/run.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/simulator.hpp"

#include "in_memory_sequence.hpp"

namespace aquaev {
namespace {

struct RunResult {
  eval::Trajectory estimate;
  int tracked_frames = 0;
  std::vector<TimeNs> tracked_ns;  ///< frames tracked by the back end (not holds)
  int reinitialisations = 0;
  TimeNs last_tracking_ns = 0;
};

/// The smoke scenario simulated once and kept in memory for every run of this file.
class SmokeData : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim_ = new sim::Simulator(sim::load_scenario("smoke"));
    packets_ = new std::vector<StereoEventPacket>();
    gt_ = new eval::Trajectory();
    e2e::simulate_into(*sim_, *packets_, *gt_);
  }
  static void TearDownTestSuite() {
    delete gt_;
    delete packets_;
    delete sim_;
  }

  static RunResult run(pipeline::Config config) {
    config.pipeline.serial = true;
    pipeline::Odometry odometry(config, sim_->rig());
    RunResult r;
    for (const auto& p : *packets_) {
      const auto f = odometry.process(p);
      if (!f.tracked) continue;
      ++r.tracked_frames;
      if (!f.still) r.tracked_ns.push_back(f.t_ns);
      r.reinitialisations = f.backend.reinitialisations;
      const auto pose = pipeline::frame_pose(f);
      if (!pose) continue;
      r.estimate.push_back(*pose);
      if (f.backend.state == backend::TrackingState::kTracking) r.last_tracking_ns = f.t_ns;
    }
    return r;
  }

  static double path_length() { return eval::path_length(*gt_); }

  static sim::Simulator* sim_;
  static std::vector<StereoEventPacket>* packets_;
  static eval::Trajectory* gt_;
};
sim::Simulator* SmokeData::sim_ = nullptr;
std::vector<StereoEventPacket>* SmokeData::packets_ = nullptr;
eval::Trajectory* SmokeData::gt_ = nullptr;

/// Fraction of the path length the ATE rmse must stay under: issue #7's target with the IMU, a
/// regression guard without it (see above).
constexpr double kImuAteBound = 0.02;
constexpr double kImuWholeAteBound = 0.03;
/// Events only this sequence went from 3.08 % to 6.38 % (in memory; bag 6.35 %) when the front
/// end's support check was switched off by default, which the randomised benchmark asked for
/// (docs/frontend.md: with the IMU 6 re-initialisations -> 0 on the development seeds, events only
/// median 13.2 % -> 12.0 %). The randomised set decides, so the regression guard moved from 6 % to
/// 8 %: a known regression on this one sequence, not a target met.
constexpr double kStereoOnlyAteBound = 0.08;
/// Where the poses of the code before issue #13 started (its IMU alignment) [s].
constexpr double kSteadyFromS = 1.17;

/// The steady-part ATE of a run (poses from kSteadyFromS on, aligned on their own) over the path.
double steady_ate_fraction(const RunResult& r, const eval::Trajectory& gt, TimeNs start_ns,
                           double len, const char* label) {
  eval::Trajectory steady;
  for (const auto& p : r.estimate) {
    if (p.t_ns >= start_ns + static_cast<TimeNs>(kSteadyFromS * 1e9)) steady.push_back(p);
  }
  if (steady.size() < 10) return 1.0;
  const auto ate = eval::compute_ate(gt, steady, eval::EvalOptions{});
  std::printf(
      "smoke (events + IMU, %s) from %.2f s: %zu poses, ATE rmse %.4f m (%.2f %% of %.2f m)\n",
      label, kSteadyFromS, steady.size(), ate.stats.rmse, 100 * ate.stats.rmse / len, len);
  return ate.stats.rmse / len;
}

/// At the default frame rate from the image motion (pipeline.frame_min_flow_px, 3 px) this
/// sequence in memory is above issue #7's target from kSteadyFromS on (2.13 % when it was
/// introduced; 2.62 % whole), while the bag run of the same scenario improved (whole trajectory
/// 2.59 % at every packet -> 1.96 %) and the randomised development and fresh seeds chose it
/// (docs/pipeline.md, "Frame rate"). The randomised set decides: the default has a regression
/// guard here (a known regression on this one sequence in memory, not a target met), and issue
/// #7's target is checked at the fixed rate it was set at
/// (StereoInertialMeetsIssue7AtTheFixedRate).
constexpr double kImuSteadyDefaultBound = 0.025;

TEST_F(SmokeData, StereoInertialTracksToTheEnd) {
  const pipeline::Config config;
  const RunResult r = run(config);
  // Poses from the start (the levelled first frame) to the end, at the rate the image motion
  // sets (pipeline.frame_min_flow_px).
  ASSERT_FALSE(r.estimate.empty());
  EXPECT_LT(r.estimate.front().t_ns, sim_->start_ns() + 500'000'000);
  EXPECT_LE(e2e::largest_gap_s(r.estimate),
            e2e::max_pose_gap_s(*packets_, config.pipeline.frame_max_interval_s));
  const auto ate = eval::compute_ate(*gt_, r.estimate, eval::EvalOptions{});
  const double len = path_length();
  std::printf(
      "smoke (events + IMU): %zu poses of %zu packets, ATE rmse %.4f m (%.2f %% of %.2f m), "
      "re-initialisations %d\n",
      r.estimate.size(), packets_->size(), ate.stats.rmse, 100 * ate.stats.rmse / len, len,
      r.reinitialisations);
  // Tracking at the end: the last tracked pose is within the final 0.2 s of data.
  EXPECT_GE(r.last_tracking_ns, sim_->end_ns() - 200'000'000);
  EXPECT_EQ(r.reinitialisations, 0);
  EXPECT_LT(ate.stats.rmse, kImuWholeAteBound * len);
  EXPECT_LT(steady_ate_fraction(r, *gt_, sim_->start_ns(), len, "default frame rate"),
            kImuSteadyDefaultBound);
}

/// Issue #7's target, like for like: every packet a frame, as when it was set.
TEST_F(SmokeData, StereoInertialMeetsIssue7AtTheFixedRate) {
  pipeline::Config config;
  config.pipeline.frame_min_flow_px = 0.0;
  const RunResult r = run(config);
  EXPECT_EQ(r.reinitialisations, 0);
  EXPECT_GE(r.tracked_ns.size(), packets_->size() * 9 / 10);
  EXPECT_LT(steady_ate_fraction(r, *gt_, sim_->start_ns(), path_length(), "every packet"),
            kImuAteBound);
}

TEST_F(SmokeData, StereoOnlyTracksToTheEnd) {
  pipeline::Config config;
  config.backend.use_imu = false;
  const RunResult r = run(config);
  // Poses from the start (the first frame) to the end, at the rate the image motion sets.
  ASSERT_FALSE(r.estimate.empty());
  EXPECT_LT(r.estimate.front().t_ns, sim_->start_ns() + 500'000'000);
  EXPECT_LE(e2e::largest_gap_s(r.estimate),
            e2e::max_pose_gap_s(*packets_, config.pipeline.frame_max_interval_s));
  const auto ate = eval::compute_ate(*gt_, r.estimate, eval::EvalOptions{});
  const double len = path_length();
  std::printf(
      "smoke (events only): %zu poses of %zu packets, ATE rmse %.4f m (%.2f %% of %.2f m), "
      "re-initialisations %d\n",
      r.estimate.size(), packets_->size(), ate.stats.rmse, 100 * ate.stats.rmse / len, len,
      r.reinitialisations);
  EXPECT_GE(r.last_tracking_ns, sim_->end_ns() - 200'000'000);
  EXPECT_EQ(r.reinitialisations, 0);
  EXPECT_LT(ate.stats.rmse, kStereoOnlyAteBound * len);
}

/// backend.motion_prior (events only): on the time-surface tracks of smoke the smooth-motion
/// prior must give a better estimate than the window alone (docs/backend.md, "Smooth motion
/// without an IMU").
TEST_F(SmokeData, StereoOnlySmoothMotionPriorHelps) {
  pipeline::Config config;
  config.backend.use_imu = false;
  const auto ate = [&](bool prior) {
    config.backend.motion_prior.enabled = prior;
    const RunResult r = run(config);
    const double a = eval::compute_ate(*gt_, r.estimate, eval::EvalOptions{}).stats.rmse;
    std::printf("smoke (events only), motion prior %s: ATE rmse %.4f m, re-initialisations %d\n",
                prior ? "on" : "off", a, r.reinitialisations);
    return a;
  };
  const double off = ate(false);
  const double on = ate(true);
  EXPECT_LT(on, off);
}

/// pipeline.frame_min_flow_px: a packet is tracked when the image has moved about that much since
/// the last frame (this sequence moves about 0.5 px per 60 Hz packet by its surface's normal
/// speed), and at least every frame_max_interval_s; 0 tracks every packet.
TEST_F(SmokeData, FrameRateFollowsTheImageMotion) {
  pipeline::Config every;
  every.pipeline.frame_min_flow_px = 0.0;
  const RunResult all = run(every);
  const pipeline::Config adaptive;
  ASSERT_GT(adaptive.pipeline.frame_min_flow_px, 0.0);
  const RunResult some = run(adaptive);
  std::printf("smoke (events + IMU): %d frames tracked at every packet, %d from the motion\n",
              static_cast<int>(all.tracked_ns.size()), static_cast<int>(some.tracked_ns.size()));
  EXPECT_GE(all.tracked_ns.size(), packets_->size() * 9 / 10);
  EXPECT_LT(some.tracked_ns.size(), all.tracked_ns.size() / 2);
  ASSERT_GE(some.tracked_ns.size(), 2u);
  double gap = 0.0;
  for (std::size_t i = 1; i < some.tracked_ns.size(); ++i) {
    gap = std::max(gap, static_cast<double>(some.tracked_ns[i] - some.tracked_ns[i - 1]) * 1e-9);
  }
  EXPECT_LE(gap, e2e::max_pose_gap_s(*packets_, adaptive.pipeline.frame_max_interval_s));
  EXPECT_EQ(some.reinitialisations, 0);
  const double len = path_length();
  const auto ate = eval::compute_ate(*gt_, some.estimate, eval::EvalOptions{});
  EXPECT_LT(ate.stats.rmse, kImuWholeAteBound * len);
}

/// Packets that do not become frames (the frame rate follows the image motion) report where the
/// estimator stands, not a default "initialising" with no re-initialisation (diagnostics.csv and
/// the live node's state read them).
TEST_F(SmokeData, PacketsBetweenFramesReportTheEstimatorState) {
  pipeline::Config config;
  config.pipeline.serial = true;
  pipeline::Odometry odometry(config, sim_->rig());
  auto state = backend::TrackingState::kInitializing;
  int reinitialisations = 0, between = 0, tracking_between = 0;
  for (const auto& p : *packets_) {
    const auto f = odometry.process(p);
    if (f.tracked) {
      state = f.backend.state;
      reinitialisations = f.backend.reinitialisations;
      continue;
    }
    ++between;
    EXPECT_EQ(f.backend.state, state) << "packet at " << f.t_ns;
    EXPECT_EQ(f.backend.reinitialisations, reinitialisations) << "packet at " << f.t_ns;
    tracking_between += f.backend.state == backend::TrackingState::kTracking ? 1 : 0;
  }
  std::printf("smoke: %d packets between frames, %d of them while tracking\n", between,
              tracking_between);
  EXPECT_GT(tracking_between, 0);
}

TEST_F(SmokeData, SerialModeIsDeterministic) {
  const RunResult a = run(pipeline::Config{});
  const RunResult b = run(pipeline::Config{});
  ASSERT_EQ(a.estimate.size(), b.estimate.size());
  ASSERT_FALSE(a.estimate.empty());
  for (std::size_t i = 0; i < a.estimate.size(); ++i) {
    EXPECT_EQ(a.estimate[i].t_ns, b.estimate[i].t_ns);
    EXPECT_EQ(a.estimate[i].p_w_b, b.estimate[i].p_w_b) << "pose " << i;
    EXPECT_EQ(a.estimate[i].q_w_b.coeffs(), b.estimate[i].q_w_b.coeffs()) << "pose " << i;
  }
}

}  // namespace
}  // namespace aquaev
