#include <sstream>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/params.hpp"
#include "aquaev/frontend/frontend.hpp"
#include "aquaev/frontend/synthetic_scene.hpp"

namespace aquaev::frontend {
namespace {

TEST(FrontendFrontend, RejectsWrongImages) {
  const synthetic::Scene scene(synthetic::builtin_scenarios().at(0).scene);
  Frontend fe(FrontendOptions{}, scene.rig());
  const cv::Mat good(260, 346, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(fe.process(0, cv::Mat(260, 346, CV_32F, cv::Scalar(0)), good), InputError);
  EXPECT_THROW(fe.process(0, cv::Mat(100, 346, CV_8UC1, cv::Scalar(0)), good), InputError);
  EXPECT_THROW(fe.process(0, good, cv::Mat(260, 340, CV_8UC1, cv::Scalar(0))), InputError);
  EXPECT_THROW(fe.process(0, good, cv::Mat(260, 346, CV_8UC3, cv::Scalar(0))), InputError);
  // A blank surface is valid and simply has no features.
  EXPECT_TRUE(fe.process(0, good, good).features.empty());
}

TEST(FrontendFrontend, MonocularWhenRightIsEmpty) {
  const auto s = synthetic::builtin_scenarios().at(2);
  const synthetic::Scene scene(s.scene);
  Frontend fe(FrontendOptions{}, scene.rig());
  const auto fr = fe.process(5, scene.render_ts(false, 0.1), cv::Mat());
  EXPECT_GT(fr.features.size(), 100U);
  EXPECT_EQ(fr.stereo_count(), 0);
  EXPECT_EQ(fr.t_ns, 5);
}

TEST(FrontendFrontend, TwoInstancesAreIndependentAndDeterministic) {
  const auto s = synthetic::builtin_scenarios().at(0);
  const synthetic::Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 3);
  FrontendOptions o;
  o.stereo.initial_depth_m = s.initial_depth_m;
  Frontend a(o, scene.rig()), b(o, scene.rig());
  for (std::size_t k = 0; k < seq.t.size(); ++k) {
    const auto fa = a.process(static_cast<TimeNs>(k), seq.left[k], seq.right[k]);
    const auto fb = b.process(static_cast<TimeNs>(k), seq.left[k], seq.right[k]);
    ASSERT_EQ(fa.features.size(), fb.features.size());
    for (std::size_t i = 0; i < fa.features.size(); ++i) {
      EXPECT_EQ(fa.features[i].id, fb.features[i].id);
      EXPECT_EQ(fa.features[i].uv_left, fb.features[i].uv_left);
      EXPECT_EQ(fa.features[i].uv_right, fb.features[i].uv_right);
    }
  }
  // Ids are per instance: both started at 0.
  Frontend c(o, scene.rig());
  const auto fc = c.process(0, seq.left[0], seq.right[0]);
  ASSERT_FALSE(fc.features.empty());
  EXPECT_EQ(fc.features.front().id, 0U);
}

TEST(FrontendFrontend, ResetForgetsTracksAndPrior) {
  const auto s = synthetic::builtin_scenarios().at(0);
  const synthetic::Scene scene(s.scene);
  const auto seq = synthetic::render_sequence(scene, s.rate_hz, 2);
  FrontendOptions o;
  o.stereo.initial_depth_m = s.initial_depth_m;
  Frontend fe(o, scene.rig());
  const auto f0 = fe.process(0, seq.left[0], seq.right[0]);
  fe.reset();
  const auto f1 = fe.process(1, seq.left[1], seq.right[1]);
  EXPECT_EQ(fe.stats().stereo.prior_from_seed, fe.stats().stereo.attempted);
  for (const auto& f : f1.features) EXPECT_EQ(f.age, 0);
  EXPECT_GT(f1.features.front().id, f0.features.back().id);  // ids keep increasing
}

TEST(FrontendFrontend, OptionsPrintAllKeys) {
  std::ostringstream out;
  params::print_yaml(out, FrontendOptions{});
  const std::string y = out.str();
  for (const char* key : {"tracker:", "max_features: 250", "stereo:", "prior: adaptive",
                          "eps_fb_px:", "initial_depth_m:", "max_epipolar_px:", "klt:",
                          "win_size: 11", "max_level: 2", "stereo_enabled: true"}) {
    EXPECT_NE(y.find(key), std::string::npos) << key << "\n" << y;
  }
  FrontendOptions a, b;
  EXPECT_EQ(a, b);
  b.stereo.prior = PriorMode::kNone;
  EXPECT_FALSE(a == b);
}

}  // namespace
}  // namespace aquaev::frontend
