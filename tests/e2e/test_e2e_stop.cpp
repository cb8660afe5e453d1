/// Issue #13's end-to-end regression: the smoke scene with background activity 0.5 Hz per pixel,
/// ten hot pixels and a 2 s full stop (7 s in all). During the stop the time surface fades to
/// noise; without the standstill hold (pipeline.hold_when_still) the tracks die there. Measured
/// on this sequence written to a bag and run with `aquaev run --serial` (docs/benchmarks.md,
/// "Noisy stop"): with the IMU the code before issue #13 gave 3.37 % of the path, now 1.77 %
/// (in memory, this test: 1.53 %), 0 re-initialisations. Since the frame rate follows the image
/// motion (pipeline.frame_min_flow_px, session 9) this test gives 2.87 % in memory (1.44 % with
/// every packet a frame, the same code): a regression on this sequence that the randomised seeds
/// did not show (docs/pipeline.md, "Frame rate"); the bound is still the code before issue #13.
/// Events only is not tested here: it gave 52.6 % before and 9.56 % with one re-initialisation
/// (bag) now, and in memory up to 28.8 % in earlier versions, because tracking resumes from the
/// image before the stop and sometimes fails (docs/pipeline.md, "Holding still").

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
  int reinitialisations = 0;
  int still_frames = 0;
};

class NoisyStop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::Scenario s = sim::load_scenario("smoke");
    s.name = "noisy-stop";
    s.duration_s = 7.0;
    s.motion.stops = 1;
    s.motion.stop_duration_s = {2.0, 2.0};
    s.events.ba_rate_hz = 0.5;
    s.events.hot_pixels = 10;
    sim_ = new sim::Simulator(s);
    packets_ = new std::vector<StereoEventPacket>();
    gt_ = new eval::Trajectory();
    e2e::simulate_into(*sim_, *packets_, *gt_);
  }
  static void TearDownTestSuite() {
    delete gt_;
    delete packets_;
    delete sim_;
  }

  static RunResult run(bool use_imu) {
    pipeline::Config config;
    config.pipeline.serial = true;
    config.backend.use_imu = use_imu;
    pipeline::Odometry odometry(config, sim_->rig());
    RunResult r;
    for (const auto& p : *packets_) {
      const auto f = odometry.process(p);
      if (!f.tracked) continue;
      r.still_frames += f.still ? 1 : 0;
      r.reinitialisations = f.backend.reinitialisations;
      const auto pose = pipeline::frame_pose(f);
      if (!pose) continue;
      r.estimate.push_back(*pose);
    }
    return r;
  }

  static double report(const char* mode, const RunResult& r) {
    const auto ate = eval::compute_ate(*gt_, r.estimate, eval::EvalOptions{});
    const double len = eval::path_length(*gt_);
    std::printf(
        "noisy stop (%s): %zu poses of %zu packets, %d still frames, ATE rmse %.4f m (%.2f %% of "
        "%.2f m), re-initialisations %d\n",
        mode, r.estimate.size(), packets_->size(), r.still_frames, ate.stats.rmse,
        100 * ate.stats.rmse / len, len, r.reinitialisations);
    return ate.stats.rmse / len;
  }

  static sim::Simulator* sim_;
  static std::vector<StereoEventPacket>* packets_;
  static eval::Trajectory* gt_;
};
sim::Simulator* NoisyStop::sim_ = nullptr;
std::vector<StereoEventPacket>* NoisyStop::packets_ = nullptr;
eval::Trajectory* NoisyStop::gt_ = nullptr;

TEST_F(NoisyStop, StereoInertialHoldsThroughTheStop) {
  const RunResult r = run(true);
  ASSERT_FALSE(r.estimate.empty());
  EXPECT_LT(r.estimate.front().t_ns, sim_->start_ns() + 500'000'000);
  EXPECT_LE(e2e::largest_gap_s(r.estimate),
            e2e::max_pose_gap_s(*packets_, pipeline::Config{}.pipeline.frame_max_interval_s));
  const double ate = report("events + IMU", r);
  EXPECT_GT(r.still_frames, 30) << "the 2 s stop was not recognised";
  EXPECT_EQ(r.reinitialisations, 0);
  EXPECT_LT(ate, 0.03);  // the code before issue #13: 3.37 %
}

}  // namespace
}  // namespace aquaev
