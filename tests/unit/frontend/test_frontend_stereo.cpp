#include <gtest/gtest.h>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/frontend/synthetic_scene.hpp"

namespace aquaev::frontend {
namespace {

using synthetic::Scenario;
using synthetic::Scene;

FrontendOptions options_for(const Scenario& s, PriorMode mode) {
  FrontendOptions o;
  o.stereo.prior = mode;
  o.stereo.initial_depth_m = s.initial_depth_m;
  return o;
}

struct Ablation {
  synthetic::SequenceRun with_prior, without_prior;
};

Ablation run_both(const Scenario& s) {
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, s.frames);
  return {synthetic::run_sequence(scene, seq, options_for(s, PriorMode::kAdaptive)),
          synthetic::run_sequence(scene, seq, options_for(s, PriorMode::kNone))};
}

// Wide baseline (disparity ~50 px) over a texture with a ~20 px period along the baseline:
// KLT from the left pixel locks onto a wrong period; the prior starts it in the right one.
TEST(FrontendStereo, PriorBeatsPlainKltOnPeriodicTexture) {
  const Scenario s = synthetic::builtin_scenarios().at(0);
  const Ablation a = run_both(s);
  const auto& w = a.with_prior.last;
  const auto& n = a.without_prior.last;
  RecordProperty("correct_with_prior", w.correct);
  RecordProperty("correct_without_prior", n.correct);
  EXPECT_GE(w.features, 200);
  EXPECT_GE(w.correct, 3 * n.correct);
  EXPECT_GE(w.correct, 100);  // a large share of the 250 features (paper: 167 of 250)
  EXPECT_GE(w.precision(), 0.95);
  EXPECT_LE(n.correct, 10);  // the plain KLT really fails here
}

TEST(FrontendStereo, PriorComesFromHistoryAfterTheFirstFrame) {
  const Scenario s = synthetic::builtin_scenarios().at(0);
  const Ablation a = run_both(s);
  const auto& st = a.with_prior.stats;
  ASSERT_GE(st.size(), 3U);
  EXPECT_EQ(st[0].stereo.prior_from_seed, st[0].stereo.attempted);  // nothing matched yet
  EXPECT_EQ(st[0].stereo.prior_from_id, 0);
  for (std::size_t k = 1; k < st.size(); ++k) {
    EXPECT_EQ(st[k].stereo.prior_from_seed, 0);
    EXPECT_GT(st[k].stereo.prior_from_id, st[k].stereo.prior_from_median) << "frame " << k;
  }
  // Without the prior no prior is used at all.
  EXPECT_EQ(a.without_prior.stats.back().stereo.prior_from_id, 0);
  EXPECT_EQ(a.without_prior.stats.back().stereo.prior_from_median, 0);
}

TEST(FrontendStereo, EveryScenarioIsPreciseWithThePrior) {
  for (const Scenario& s : synthetic::builtin_scenarios()) {
    const Scene scene(s.scene);
    const auto seq = synthetic::render_sequence(scene, s.rate_hz, s.frames);
    const auto run = synthetic::run_sequence(scene, seq, options_for(s, PriorMode::kAdaptive));
    EXPECT_GE(run.last.precision(), 0.95) << s.name;
    EXPECT_GE(run.last.correct, 150) << s.name;
  }
}

// Small disparity over a non-repetitive texture: plain KLT works too (the prior is not needed).
TEST(FrontendStereo, PlainKltWorksOnRandomTextureWithSmallDisparity) {
  const Scenario s = synthetic::builtin_scenarios().at(2);
  const Ablation a = run_both(s);
  EXPECT_GE(a.without_prior.last.precision(), 0.95);
  EXPECT_GE(a.without_prior.last.correct, 150);
}

TEST(FrontendStereo, MatchedPixelsAreConsistentWithBearings) {
  const Scenario s = synthetic::builtin_scenarios().at(0);
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 2);
  const auto run = synthetic::run_sequence(scene, seq, options_for(s, PriorMode::kAdaptive));
  int checked = 0;
  for (const auto& f : run.last_tracks.features) {
    if (!f.uv_right) continue;
    ASSERT_TRUE(f.xn_right.has_value());
    Eigen::Vector2d uv;
    ASSERT_TRUE(scene.rig().right->project(f.xn_right->homogeneous(), uv));
    EXPECT_NEAR((uv - *f.uv_right).norm(), 0.0, 1e-3);
    ASSERT_TRUE(scene.rig().left->project(f.xn_left.homogeneous(), uv));
    EXPECT_NEAR((uv - f.uv_left).norm(), 0.0, 1e-3);
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

// A calibration whose right principal point is off by a few pixels (cy): every true match lies
// that far from its calibrated epipolar line. The online offset estimate finds it, the gate keeps
// the matches, and the corrected right bearings are the true ones.
struct MiscalibratedRun {
  std::vector<FrontendStats> stats;
  FrameTracks last;
};

MiscalibratedRun run_miscalibrated(const Scene& scene, const synthetic::Sequence& seq,
                                   double cy_error_px, bool estimate) {
  StereoRig believed = scene.rig();
  const CameraModel& r = *believed.right;
  believed.right = make_camera(r.distortion_model(), r.width(), r.height(),
                               {r.fx(), r.fy(), r.cx(), r.cy() + cy_error_px}, r.distortion());
  FrontendOptions o = options_for(synthetic::builtin_scenarios().at(0), PriorMode::kAdaptive);
  o.stereo.epipolar_offset.enabled = estimate;
  Frontend fe(o, believed);
  MiscalibratedRun run;
  for (std::size_t k = 0; k < seq.t.size(); ++k) {
    run.last = fe.process(from_seconds(seq.t[k]), seq.left[k], seq.right[k]);
    run.stats.push_back(fe.stats());
  }
  return run;
}

TEST(FrontendStereo, EpipolarOffsetOfAMiscalibratedRigIsEstimatedAndCorrected) {
  Scenario s = synthetic::builtin_scenarios().at(0);
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 16);
  for (const double err : {-5.0, 4.0}) {
    const auto off = run_miscalibrated(scene, seq, err, false);
    const auto on = run_miscalibrated(scene, seq, err, true);
    const auto& st = on.stats.back().stereo;
    RecordProperty("matched_without_estimate", off.stats.back().stereo.matched);
    RecordProperty("matched_with_estimate", st.matched);
    // A true right pixel v is at (v - cy - err) / f in the believed camera: err above its line.
    EXPECT_NEAR(st.epipolar_offset_px, -err, 0.5) << "cy error " << err;
    EXPECT_LE(off.stats.back().stereo.matched, 20) << "the gate rejects them without the estimate";
    EXPECT_GE(st.matched, 150) << "cy error " << err;
    // Corrected bearings agree with the true camera's bearing of the true right pixel.
    int checked = 0, close = 0;
    for (const auto& f : on.last.features) {
      if (!f.xn_right) continue;
      const auto uv_true = scene.right_of(seq.t.back(), f.uv_left);
      Eigen::Vector2d xn_true;
      if (!uv_true || !scene.rig().right->undistort(*uv_true, xn_true)) continue;
      ++checked;
      close += (xn_true - *f.xn_right).norm() * scene.rig().right->fx() < 1.0 ? 1 : 0;
    }
    ASSERT_GT(checked, 100);
    EXPECT_GE(close, 0.9 * checked) << "cy error " << err;
  }
}

// With a correct calibration the estimate stays near zero and changes nothing.
TEST(FrontendStereo, EpipolarOffsetStaysNearZeroWhenTheCalibrationIsRight) {
  const Scenario s = synthetic::builtin_scenarios().at(0);
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 8);
  const auto run = synthetic::run_sequence(scene, seq, options_for(s, PriorMode::kAdaptive));
  EXPECT_NEAR(run.stats.back().stereo.epipolar_offset_px, 0.0, 0.3);
  EXPECT_GE(run.stats.back().stereo.epipolar_votes, 100);
}

}  // namespace
}  // namespace aquaev::frontend
