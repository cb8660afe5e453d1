// The epipolar offset estimator on synthetic votes: a cluster of true matches at the offset
// plus wrong matches spread uniformly over the search window.
#include <random>

#include <gtest/gtest.h>

#include "aquaev/frontend/epipolar_offset.hpp"

namespace aquaev::frontend {
namespace {

struct Stream {
  double offset_px;  ///< where the true matches are
  int true_votes;    ///< per frame
  int wrong_votes;   ///< per frame, uniform over ±search_px
  double noise_px = 0.3;
};

/// Feeds `frames` frames; returns the largest |estimate - offset| over the frames after
/// `settle` and the final estimate.
std::pair<double, double> feed(EpipolarOffsetEstimator& e, const Stream& s, int frames, int settle,
                               std::mt19937& rng) {
  const EpipolarOffsetOptions o;
  std::normal_distribution<double> noise(0.0, s.noise_px);
  std::uniform_real_distribution<double> wrong(-o.search_px, o.search_px);
  double worst = 0.0;
  for (int f = 0; f < frames; ++f) {
    for (int i = 0; i < s.true_votes; ++i) e.vote(s.offset_px + noise(rng));
    for (int i = 0; i < s.wrong_votes; ++i) e.vote(wrong(rng));
    e.end_frame();
    if (f >= settle) worst = std::max(worst, std::abs(e.offset_px() - s.offset_px));
  }
  return {worst, e.offset_px()};
}

TEST(EpipolarOffset, FindsTheClusterAmongWrongMatches) {
  std::mt19937 rng(3);
  for (const double offset : {-3.8, 2.45, 0.0, 6.0}) {
    EpipolarOffsetEstimator e{EpipolarOffsetOptions{}};
    // 40 % of the votes right: within 0.25 px after 20 frames, for 500 frames.
    const auto [worst, last] = feed(e, {offset, 20, 30}, 520, 20, rng);
    EXPECT_LT(worst, 0.25) << "offset " << offset;
    EXPECT_TRUE(e.locked());
  }
}

TEST(EpipolarOffset, DoesNotWanderWhenNoMatchIsRight) {
  // Only wrong matches (noise, repetitive texture): the estimate stays where it was, for
  // thousands of frames, at 0 from the start and at a value found earlier.
  std::mt19937 rng(5);
  EpipolarOffsetEstimator e{EpipolarOffsetOptions{}};
  auto [worst, last] = feed(e, {0.0, 0, 40}, 3000, 0, rng);
  EXPECT_EQ(worst, 0.0);
  feed(e, {2.45, 30, 10}, 100, 0, rng);
  EXPECT_NEAR(e.offset_px(), 2.45, 0.25);
  std::tie(worst, last) = feed(e, {2.45, 0, 40}, 3000, 0, rng);
  EXPECT_LT(worst, 0.25) << "wandered to " << last;
}

TEST(EpipolarOffset, FollowsAChangeAndIgnoresVotesOutsideTheWindow) {
  std::mt19937 rng(7);
  EpipolarOffsetEstimator e{EpipolarOffsetOptions{}};
  feed(e, {1.0, 30, 10}, 100, 0, rng);
  EXPECT_NEAR(e.offset_px(), 1.0, 0.2);
  const auto [worst, last] = feed(e, {-2.0, 30, 10}, 200, 100, rng);  // the rig moved
  EXPECT_LT(worst, 0.25);
  for (int f = 0; f < 100; ++f) {
    for (int i = 0; i < 50; ++i) e.vote(20.0);  // far outside ±search_px
    e.end_frame();
  }
  EXPECT_EQ(e.frame_votes(), 0);
  EXPECT_NEAR(e.offset_px(), last, 1e-12);
}

}  // namespace
}  // namespace aquaev::frontend
