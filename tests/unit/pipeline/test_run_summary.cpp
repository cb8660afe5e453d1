// summary.json (RunSummary::to_json): every figure a run reports, optional ones only when known.
#include <gtest/gtest.h>

#include "aquaev/pipeline/run.hpp"

using namespace aquaev;

TEST(RunSummary, JsonHoldsTheFiguresAndTheRightCameraEstimate) {
  pipeline::RunSummary s;
  s.frames = 120;
  s.poses = 118;
  s.reinitialisations = 1;
  s.stereo_scale = 0.0125;
  s.stereo_offset_px = -0.75;
  const auto j = s.to_json();
  EXPECT_EQ(j.at("frames"), 120);
  EXPECT_EQ(j.at("poses"), 118);
  EXPECT_EQ(j.at("reinitialisations"), 1);
  EXPECT_DOUBLE_EQ(j.at("stereo_scale").get<double>(), 0.0125);
  EXPECT_DOUBLE_EQ(j.at("stereo_offset_px").get<double>(), -0.75);
  // Without ground truth and before a pose, these are absent rather than zero.
  EXPECT_FALSE(j.contains("ate_rmse_m"));
  EXPECT_FALSE(j.contains("ate_time_rmse_m"));
  EXPECT_FALSE(j.contains("first_pose_s"));
  EXPECT_FALSE(j.contains("coverage"));
  s.ate_rmse_m = 0.02;
  EXPECT_DOUBLE_EQ(s.to_json().at("ate_rmse_m").get<double>(), 0.02);
  s.ate_time_rmse_m = 0.025;
  EXPECT_DOUBLE_EQ(s.to_json().at("ate_time_rmse_m").get<double>(), 0.025);
}
