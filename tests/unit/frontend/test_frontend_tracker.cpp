#include <algorithm>
#include <cstdio>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "aquaev/core/time.hpp"
#include "aquaev/frontend/frontend.hpp"
#include "aquaev/frontend/synthetic_scene.hpp"

namespace aquaev::frontend {
namespace {

using synthetic::Scene;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 1e9 : v[v.size() / 2];
}

/// Median distance, at the last frame, between each feature tracked since frame 0 and the
/// ground-truth projection of the scene point it started on.
struct TemporalResult {
  double median_err_px = 1e9;
  int survivors = 0;
};

TemporalResult temporal_error(const synthetic::Scenario& s, int frames) {
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, frames);
  FrontendOptions o;
  o.stereo_enabled = false;
  const auto run = synthetic::run_sequence(scene, seq, o);
  std::map<std::uint64_t, Eigen::Vector2d> start;
  for (const auto& f : run.tracks.front().features) start[f.id] = f.uv_left;
  std::vector<double> err;
  for (const auto& f : run.tracks.back().features) {
    const auto it = start.find(f.id);
    if (it == start.end()) continue;
    const auto gt = scene.flow_left(seq.t.front(), it->second, seq.t.back());
    if (gt) err.push_back((*gt - f.uv_left).norm());
  }
  return {median(err), static_cast<int>(err.size())};
}

TEST(FrontendTracker, TracksFollowGroundTruthOnRandomTexture) {
  const auto r = temporal_error(synthetic::builtin_scenarios().at(2), 10);
  EXPECT_GE(r.survivors, 150);
  EXPECT_LT(r.median_err_px, 1.0);
}

TEST(FrontendTracker, TracksFollowGroundTruthOnPeriodicTexture) {
  const auto r = temporal_error(synthetic::builtin_scenarios().at(0), 10);
  EXPECT_GE(r.survivors, 150);
  EXPECT_LT(r.median_err_px, 1.0);
}

TEST(FrontendTracker, IdsAreUniqueIncreasingAndAgesCount) {
  const auto s = synthetic::builtin_scenarios().at(0);
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 6);
  FrontendOptions o;
  o.stereo_enabled = false;
  const auto run = synthetic::run_sequence(scene, seq, o);
  std::map<std::uint64_t, int> born;  // id -> frame of first appearance
  std::uint64_t max_id_so_far = 0;
  bool any = false;
  for (std::size_t k = 0; k < run.tracks.size(); ++k) {
    const auto& fr = run.tracks[k];
    EXPECT_EQ(fr.t_ns, from_seconds(seq.t[k]));
    EXPECT_LE(static_cast<int>(fr.features.size()), o.tracker.max_features);
    std::vector<std::uint64_t> ids;
    for (const auto& f : fr.features) {
      ids.push_back(f.id);
      if (f.age == 0) {
        EXPECT_FALSE(born.count(f.id)) << "reused id " << f.id;
        if (any) {
          EXPECT_GT(f.id, max_id_so_far);
        }
        born[f.id] = static_cast<int>(k);
      } else {
        ASSERT_TRUE(born.count(f.id)) << "tracked id never born " << f.id;
        EXPECT_EQ(f.age, static_cast<int>(k) - born[f.id]);
      }
      EXPECT_FALSE(f.uv_right.has_value());  // stereo disabled
    }
    for (const auto id : ids) max_id_so_far = std::max(max_id_so_far, id);
    any = any || !ids.empty();
    std::sort(ids.begin(), ids.end());
    EXPECT_TRUE(std::adjacent_find(ids.begin(), ids.end()) == ids.end()) << "duplicate id";
  }
}

TEST(FrontendTracker, OldestTracksSurviveThinning) {
  // Tracks are kept oldest-first: after a few frames most output features are old ones.
  const auto s = synthetic::builtin_scenarios().at(2);
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 5);
  FrontendOptions o;
  o.stereo_enabled = false;
  const auto run = synthetic::run_sequence(scene, seq, o);
  int old = 0;
  for (const auto& f : run.tracks.back().features) old += f.age == 4 ? 1 : 0;
  EXPECT_GE(old, 150);
  // Features keep the minimum distance.
  const auto& fs = run.tracks.back().features;
  int too_close = 0;
  for (std::size_t i = 0; i < fs.size(); ++i) {
    for (std::size_t j = i + 1; j < fs.size(); ++j) {
      if ((fs[i].uv_left - fs[j].uv_left).norm() < o.tracker.min_distance_px - 1.0) ++too_close;
    }
  }
  EXPECT_EQ(too_close, 0);
}

TEST(FrontendTracker, BorderIsMasked) {
  const auto s = synthetic::builtin_scenarios().at(2);
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 3);
  FrontendOptions o;
  o.stereo_enabled = false;
  o.tracker.border_px = 20;
  const auto run = synthetic::run_sequence(scene, seq, o);
  for (const auto& fr : run.tracks) {
    for (const auto& f : fr.features) {
      EXPECT_TRUE(scene.rig().left->in_image(f.uv_left, 20.0)) << f.uv_left.transpose();
    }
  }
}

/// A stop: frames 0-3 rich, frames 4-7 fading (a time surface without new events decays
/// uniformly: grey levels times `fade` per frame, as a slowing camera's surface does), then a
/// hold (no frames), then frame 11 rich again. Returns how many features of frame 7 are found
/// in frame 11 and their median error against the ground truth.
struct ResumeResult {
  int survivors = 0;
  double median_err_px = 1e9;
  int resumed = 0;
};

ResumeResult resume_after_fade(bool resume, int resume_span, double fade) {
  const auto s = synthetic::builtin_scenarios().at(2);
  const Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 12);
  FrontendOptions o;
  o.stereo_enabled = false;
  o.tracker.resume_span = resume_span;
  Frontend fe(o, scene.rig());
  for (int k = 0; k < 4; ++k) fe.process(from_seconds(seq.t[k]), seq.left[k], cv::Mat());
  FrameTracks before;
  double scale = 1.0;
  for (int k = 4; k < 8; ++k) {
    scale *= fade;
    cv::Mat faded;
    seq.left[k].convertTo(faded, CV_8U, scale);
    before = fe.process(from_seconds(seq.t[k]), faded, cv::Mat());
  }
  const FrameTracks after = fe.process(from_seconds(seq.t[11]), seq.left[11], cv::Mat(), resume);
  std::map<std::uint64_t, Eigen::Vector2d> held;
  for (const auto& f : before.features) held[f.id] = f.uv_left;
  std::vector<double> err;
  for (const auto& f : after.features) {
    const auto it = held.find(f.id);
    if (it == held.end()) continue;
    const auto gt = scene.flow_left(seq.t[7], it->second, seq.t[11]);
    if (gt) err.push_back((*gt - f.uv_left).norm());
  }
  return {static_cast<int>(err.size()), median(err), fe.stats().tracker.resumed};
}

TEST(FrontendTracker, ResumesAfterAHoldFromTheRichestRecentFrame) {
  const ResumeResult with = resume_after_fade(true, 24, 0.6);
  const ResumeResult without = resume_after_fade(true, 0, 0.6);
  const ResumeResult not_held = resume_after_fade(false, 24, 0.6);
  std::printf(
      "after a faded frame and a hold: %d tracks found again from the richer frame "
      "(%d searched there, median error %.2f px), %d from the faded one (%.2f px), "
      "%d without the resume flag\n",
      with.survivors, with.resumed, with.median_err_px, without.survivors, without.median_err_px,
      not_held.survivors);
  EXPECT_GT(with.resumed, 0);
  EXPECT_EQ(without.resumed, 0);
  EXPECT_EQ(not_held.resumed, 0);
  EXPECT_GE(with.survivors, without.survivors + 20);
  EXPECT_LT(with.median_err_px, 1.0);
}

}  // namespace
}  // namespace aquaev::frontend
