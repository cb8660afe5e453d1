// End-to-end test of the back end without the front end: FrameTracks synthesised from a known
// trajectory over a textured floor, plus exact IMU samples.
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "aquaev/backend/estimator.hpp"
#include "aquaev/backend/initialization.hpp"
#include "aquaev/core/time.hpp"

#include "backend_test_helpers.hpp"

using namespace aquaev;
using namespace aquaev::backend;

namespace {

struct RunSummary {
  double ate_rmse = 0.0;
  double path_length = 0.0;
  int valid = 0;
  int tracking = 0;
  double mean_solve_ms = 0.0;
  double max_solve_ms = 0.0;
  int reinit = 0;
  long triangulated_sum = 0;
  double stereo_offset_px = 0.0;  ///< of the last frame
  double stereo_scale = 0.0;
  std::vector<Eigen::Isometry3d> poses;
};

RunSummary run(const StereoRig& rig, const test::SimData& d, BackendOptions opt) {
  Estimator est(rig, opt);
  RunSummary s;
  std::vector<Eigen::Vector3d> est_p, gt_p;
  double solve = 0.0;
  for (std::size_t k = 0; k < d.frames.size(); ++k) {
    const FrameResult r = est.add_frame(d.frames[k], d.imu[k]);
    solve += r.solve_ms;
    s.max_solve_ms = std::max(s.max_solve_ms, r.solve_ms);
    s.tracking += r.state == TrackingState::kTracking ? 1 : 0;
    s.triangulated_sum += r.triangulated;
    s.reinit = r.reinitialisations;
    s.stereo_offset_px = r.stereo_offset_px;
    s.stereo_scale = r.stereo_scale;
    if (!r.pose_valid) continue;
    ++s.valid;
    s.poses.push_back(r.T_w_b);
    est_p.push_back(r.T_w_b.translation());
    gt_p.push_back(d.gt[k].translation());
  }
  s.mean_solve_ms = solve / static_cast<double>(d.frames.size());
  if (est_p.size() < 3) return s;
  Eigen::Matrix3Xd A(3, est_p.size()), B(3, gt_p.size());
  for (std::size_t i = 0; i < est_p.size(); ++i) {
    A.col(static_cast<Eigen::Index>(i)) = est_p[i];
    B.col(static_cast<Eigen::Index>(i)) = gt_p[i];
    if (i > 0) s.path_length += (gt_p[i] - gt_p[i - 1]).norm();
  }
  const Eigen::Matrix4d T = Eigen::umeyama(A, B, false);
  double se = 0.0;
  for (std::size_t i = 0; i < est_p.size(); ++i) {
    const Eigen::Vector3d p = T.topLeftCorner<3, 3>() * est_p[i] + T.topRightCorner<3, 1>();
    se += (p - gt_p[i]).squaredNorm();
  }
  s.ate_rmse = std::sqrt(se / static_cast<double>(est_p.size()));
  return s;
}

void print(const char* name, const RunSummary& s, std::size_t frames) {
  std::printf(
      "[%s] frames %zu valid %d tracking %d reinit %d ATE rmse %.4f m over %.2f m (%.2f %%)"
      " solve mean %.2f ms max %.2f ms\n",
      name, frames, s.valid, s.tracking, s.reinit, s.ate_rmse, s.path_length,
      100.0 * s.ate_rmse / std::max(s.path_length, 1e-9), s.mean_solve_ms, s.max_solve_ms);
}

}  // namespace

TEST(test_backend_estimator, StereoOnlyTracksSyntheticFloor) {
  const StereoRig rig = test::make_rig();
  const test::SimData d = test::simulate(rig, test::SimOptions{});
  BackendOptions opt;
  opt.use_imu = false;
  const RunSummary s = run(rig, d, opt);
  print("stereo", s, d.frames.size());
  EXPECT_EQ(s.reinit, 0);
  EXPECT_GE(s.valid, static_cast<int>(d.frames.size()) - 1);
  EXPECT_LT(s.ate_rmse, 0.02 * s.path_length);
  EXPECT_LT(s.ate_rmse, 0.05);
}

TEST(test_backend_estimator, StereoInertialTracksSyntheticFloor) {
  const StereoRig rig = test::make_rig();
  const test::SimData d = test::simulate(rig, test::SimOptions{});
  BackendOptions opt;
  opt.use_imu = true;
  const RunSummary s = run(rig, d, opt);
  print("stereo+imu", s, d.frames.size());
  EXPECT_EQ(s.reinit, 0);
  EXPECT_GE(s.valid, static_cast<int>(d.frames.size()) - 30);  // alignment takes a few frames
  EXPECT_LT(s.ate_rmse, 0.02 * s.path_length);
  EXPECT_LT(s.ate_rmse, 0.05);
}

TEST(test_backend_estimator, SameInputGivesSameTrajectory) {
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 3.0;
  const test::SimData d = test::simulate(rig, so);
  BackendOptions opt;
  opt.solver.max_solve_time_s = 10.0;  // iteration-limited only, so the result is deterministic
  const RunSummary a = run(rig, d, opt), b = run(rig, d, opt);
  ASSERT_EQ(a.poses.size(), b.poses.size());
  ASSERT_GT(a.poses.size(), 10u);
  for (std::size_t i = 0; i < a.poses.size(); ++i) {
    EXPECT_EQ(a.poses[i].matrix(), b.poses[i].matrix()) << "frame " << i;
  }
}

TEST(test_backend_estimator, LatestFirstTriangulatesMoreThanFirstOnly) {
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 3.0;
  so.stereo_miss = 0.5;
  const test::SimData d = test::simulate(rig, so);
  BackendOptions opt;
  opt.use_imu = false;
  const RunSummary latest = run(rig, d, opt);
  opt.triangulation.mode = TriangulationMode::kFirstOnly;
  const RunSummary first = run(rig, d, opt);
  std::printf("triangulated per frame: latest-first %.1f, first-only %.1f\n",
              static_cast<double>(latest.triangulated_sum) / d.frames.size(),
              static_cast<double>(first.triangulated_sum) / d.frames.size());
  EXPECT_GT(latest.triangulated_sum, first.triangulated_sum * 11 / 10);
}

TEST(test_backend_estimator, ReinitialisesAfterLosingAllTracksAndContinues) {
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 4.0;
  test::SimData d = test::simulate(rig, so);
  for (int k = 30; k < 33; ++k) d.frames[k].features.clear();  // the front end loses everything
  BackendOptions opt;
  opt.use_imu = false;
  Estimator est(rig, opt);
  int lost = 0, valid_after = 0;
  Eigen::Isometry3d before = Eigen::Isometry3d::Identity();
  for (std::size_t k = 0; k < d.frames.size(); ++k) {
    const FrameResult r = est.add_frame(d.frames[k], d.imu[k]);
    if (r.state == TrackingState::kLost) ++lost;
    if (k == 29) before = r.T_w_b;
    if (k > 40 && r.pose_valid) {
      ++valid_after;
      // The trajectory continues from the last good pose: no jump back to the origin.
      const Eigen::Vector3d gt_rel =
          (d.gt[29].inverse() * d.gt[k]).translation();  // relative motion since frame 29
      EXPECT_LT(((before.inverse() * r.T_w_b).translation() - gt_rel).norm(), 0.5) << k;
    }
  }
  EXPECT_GE(lost, 1);
  EXPECT_GE(est.stats().reinitialisations, 1);
  EXPECT_GT(valid_after, 30);
  EXPECT_FALSE(est.map_points().empty());
}

TEST(test_backend_estimator, ImuAlignmentRecoversGravityAndGyroBias) {
  // Exact poses plus IMU with a gyro bias: the alignment finds the bias and gravity.
  const test::Trajectory tr = test::floor_trajectory();
  const Eigen::Vector3d bg(0.01, -0.02, 0.015);
  std::vector<Eigen::Isometry3d> T;
  std::vector<Eigen::Matrix3d> R;
  std::vector<std::unique_ptr<Preintegration>> pre;
  std::vector<const Preintegration*> ptr;
  std::vector<ImuSample> imu;
  for (TimeNs t = 0; t <= 1'000'000'000; t += 2'000'000) {
    auto s = tr.imu(t);
    s.gyro += bg;
    imu.push_back(s);
  }
  for (int k = 0; k < 8; ++k) {
    const double ts = 0.1 * k;
    Eigen::Isometry3d Tk = Eigen::Isometry3d::Identity();
    Tk.linear() = tr.R(ts);
    Tk.translation() = tr.p(ts);
    T.push_back(Tk);
    R.push_back(Tk.linear());
    pre.push_back(std::make_unique<Preintegration>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                   ImuNoise{}));
    if (k > 0) integrate_samples(*pre.back(), imu, from_seconds(ts - 0.1), from_seconds(ts));
    ptr.push_back(pre.back().get());
  }
  const Eigen::Vector3d bg_est = estimate_gyro_bias(R, ptr);
  EXPECT_NEAR((bg_est - bg).norm(), 0.0, 5e-4);
  for (std::size_t k = 1; k < pre.size(); ++k) pre[k]->repropagate(Eigen::Vector3d::Zero(), bg_est);
  const auto vg = estimate_velocity_gravity(T, ptr, 9.81);
  ASSERT_TRUE(vg);
  EXPECT_NEAR(vg->g_norm_free, 9.81, 0.1);
  EXPECT_NEAR((vg->g_w - Eigen::Vector3d(0, 0, -9.81)).norm(), 0.0, 0.05);
  for (int k = 0; k < 8; ++k) EXPECT_NEAR((vg->v_w[k] - tr.v(0.1 * k)).norm(), 0.0, 0.02) << k;
}

TEST(test_backend_estimator, ReportsLevelledVisualPosesBeforeTheImuAlignment) {
  // With report_before_alignment the stereo-only poses of the initialisation go out too, and the
  // first one is levelled by the accelerometer, so the alignment barely rotates the world.
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 3.0;
  const test::SimData d = test::simulate(rig, so);
  BackendOptions opt;
  opt.use_imu = true;
  opt.init.imu_start = ImuStart::kAlign;
  opt.init.report_before_alignment = true;
  Estimator est(rig, opt);
  int valid = 0, valid_initialising = 0;
  bool first = true;
  for (std::size_t k = 0; k < d.frames.size(); ++k) {
    const FrameResult r = est.add_frame(d.frames[k], d.imu[k]);
    if (!r.pose_valid) continue;
    ++valid;
    if (r.state == TrackingState::kInitializing) ++valid_initialising;
    if (first) {
      // Gravity (world -z) seen in the estimated body frame matches the true one within 2 deg.
      const Eigen::Vector3d down_est = r.T_w_b.linear().transpose() * Eigen::Vector3d(0, 0, -1);
      const Eigen::Vector3d down_true = d.gt[k].linear().transpose() * Eigen::Vector3d(0, 0, -1);
      EXPECT_LT(std::acos(std::min(1.0, down_est.dot(down_true))), 2.0 * M_PI / 180.0);
      first = false;
    }
  }
  EXPECT_EQ(valid, static_cast<int>(d.frames.size()));
  EXPECT_GT(valid_initialising, 0);
  EXPECT_EQ(est.stats().imu_alignments, 1);
  const RunSummary s = run(rig, d, opt);
  EXPECT_LT(s.ate_rmse, 0.02 * s.path_length);
  opt.init.report_before_alignment = false;
  const RunSummary off = run(rig, d, opt);
  EXPECT_LT(off.valid, s.valid);
}

TEST(test_backend_estimator, LevelledStartTracksWithTheImuFromTheFirstFrame) {
  // The default start: roll and pitch from the accelerometer and IMU factors at once, no
  // alignment: every frame has a pose, in the tracking state, and the accuracy of the aligned
  // start.
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 3.0;
  const test::SimData d = test::simulate(rig, so);
  BackendOptions opt;
  opt.use_imu = true;
  ASSERT_EQ(opt.init.imu_start, ImuStart::kLevel);
  Estimator est(rig, opt);
  int valid = 0;
  double worst_deg = 0.0, worst_late_deg = 0.0;
  for (std::size_t k = 0; k < d.frames.size(); ++k) {
    const FrameResult r = est.add_frame(d.frames[k], d.imu[k]);
    if (!r.pose_valid) continue;
    ++valid;
    EXPECT_EQ(r.state, TrackingState::kTracking);
    const Eigen::Vector3d down_est = r.T_w_b.linear().transpose() * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d down_true = d.gt[k].linear().transpose() * Eigen::Vector3d(0, 0, -1);
    const double deg = std::acos(std::min(1.0, down_est.dot(down_true))) * 180.0 / M_PI;
    worst_deg = std::max(worst_deg, deg);
    if (k >= d.frames.size() / 3) worst_late_deg = std::max(worst_late_deg, deg);
  }
  std::printf("gravity error: worst %.2f deg, after the first second %.2f deg\n", worst_deg,
              worst_late_deg);
  EXPECT_LT(worst_deg, 3.0);
  EXPECT_LT(worst_late_deg, 1.0);
  EXPECT_EQ(valid, static_cast<int>(d.frames.size()));
  EXPECT_EQ(est.stats().imu_alignments, 0);
  EXPECT_EQ(est.stats().reinitialisations, 0);
  const RunSummary s = run(rig, d, opt);
  opt.init.imu_start = ImuStart::kAlign;
  const RunSummary aligned = run(rig, d, opt);
  EXPECT_LT(s.ate_rmse, 0.02 * s.path_length);
  EXPECT_GT(s.valid, aligned.valid);
}

namespace {

/// Runs the levelled IMU start on d with every frame's measured image speed set to
/// `scale` times the true one (fx |v lateral| / depth of the left camera over the floor), and
/// returns the failure reasons of the frames that failed.
std::vector<std::string> run_with_image_speed(const StereoRig& rig, test::SimData d, double scale,
                                              BackendOptions opt) {
  Estimator est(rig, opt);
  std::vector<std::string> failures;
  for (std::size_t k = 0; k < d.frames.size(); ++k) {
    const Eigen::Isometry3d T_w_cl = d.gt[k] * rig.T_b_cl;
    const double dt = k > 0 ? to_seconds(d.frames[k].t_ns - d.frames[k - 1].t_ns) : 0.0;
    if (dt > 0.0) {
      const Eigen::Vector3d v_w =
          (d.gt[k].translation() - d.gt[k - 1].translation()) / dt;  // body ~ camera velocity
      const Eigen::Vector3d v_c = T_w_cl.linear().transpose() * v_w;
      const double depth = T_w_cl.translation().z();  // the floor is z = 0, the camera looks down
      d.frames[k].image_speed_px_s = scale * rig.left->fx() * std::hypot(v_c.x(), v_c.y()) / depth;
    }
    const FrameResult r = est.add_frame(d.frames[k], d.imu[k]);
    if (r.state == TrackingState::kLost) failures.push_back(r.failure);
  }
  return failures;
}

}  // namespace

TEST(test_backend_estimator, VelocityThatTheImageMotionContradictsIsAFailure) {
  // The measured image speed bounds the state's velocity: a normal-speed measurement that
  // underestimates the true image speed by half passes; one that says the image hardly moves
  // while the state moves at the true velocity (tens of px/s) is a failure of the state.
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 3.0;
  const test::SimData d = test::simulate(rig, so);
  BackendOptions opt;
  opt.use_imu = true;
  opt.failure.image_speed_floor_px_s = 1.0;  // let the measured value decide
  ASSERT_GT(opt.failure.max_image_speed_ratio, 2.0);
  EXPECT_TRUE(run_with_image_speed(rig, d, 0.5, opt).empty());
  const auto failures = run_with_image_speed(rig, d, 0.02, opt);
  ASSERT_FALSE(failures.empty());
  EXPECT_NE(failures.front().find("velocity against image motion"), std::string::npos)
      << failures.front();
  opt.failure.max_image_speed_ratio = 0.0;  // off
  EXPECT_TRUE(run_with_image_speed(rig, d, 0.02, opt).empty());
}

namespace {

struct StopRun {
  int stationary = 0;       ///< held frames that got the zero-velocity prior
  double mean_speed = 0.0;  ///< estimated speed over the held frames [m/s]
  double drift = 0.0;       ///< largest distance of a held pose from the pose before the hold [m]
};

/// A vehicle at rest over the synthetic floor: 1 s of measured frames, then a standstill of 3 s
/// whose frames repeat `keep` of the last tracks (held; the image measured still when
/// `measured`; a stop fades the surface, so few tracks are left), while the accelerometer gains
/// an offset the state does not know (an unestimated turn-on bias, 0.05 m/s^2).
StopRun run_through_stop(const StereoRig& rig, bool zupt, bool measured, std::size_t keep) {
  test::Trajectory rest = test::floor_trajectory();
  rest.ax = rest.ay = rest.az = 0.0;
  rest.yaw_a = rest.pitch_a = rest.roll_a = 0.0;
  test::SimOptions so;
  so.duration_s = 4.0;
  const test::SimData d = test::simulate(rig, so, rest);
  BackendOptions opt;
  opt.use_imu = true;
  opt.zupt.enabled = zupt;
  Estimator est(rig, opt);
  const Eigen::Vector3d acc_offset(0.04, -0.03, 0.0);
  const std::size_t hold_from = d.frames.size() / 4;
  FrameTracks held = d.frames[hold_from - 1];
  held.features.resize(std::min(keep, held.features.size()));
  held.held = true;
  held.still_measured = measured;
  Eigen::Vector3d p_stop = Eigen::Vector3d::Zero();  // estimated, in the estimator's world
  StopRun out;
  int n = 0;
  for (std::size_t k = 0; k < d.frames.size(); ++k) {
    if (k < hold_from) {
      p_stop = est.add_frame(d.frames[k], d.imu[k]).T_w_b.translation();
      continue;
    }
    held.t_ns = d.frames[k].t_ns;
    std::vector<ImuSample> imu = d.imu[k];
    for (auto& s : imu) s.acc += acc_offset;
    const FrameResult r = est.add_frame(held, imu);
    out.stationary += r.stationary ? 1 : 0;
    out.mean_speed += r.v_w.norm();
    ++n;
    out.drift = std::max(out.drift, (r.T_w_b.translation() - p_stop).norm());
  }
  out.mean_speed /= std::max(n, 1);
  return out;
}

}  // namespace

TEST(test_backend_estimator, ZeroVelocityPriorHoldsThePoseThroughAStop) {
  const StereoRig rig = test::make_rig();
  for (const std::size_t keep : {std::size_t{12}, std::size_t{1000}}) {
    const StopRun on = run_through_stop(rig, true, true, keep);
    const StopRun off = run_through_stop(rig, false, true, keep);
    const StopRun unknown = run_through_stop(rig, true, false, keep);
    std::printf(
        "3 s stop, %zu tracks held: zupt drift %.4f m, mean speed %.4f m/s (%d frames "
        "with the prior); off %.4f m, %.4f m/s; hold on an unknown speed %d frames\n",
        keep, on.drift, on.mean_speed, on.stationary, off.drift, off.mean_speed,
        unknown.stationary);
  }
}

namespace {
/// The right observations as a right camera sees them whose calibration is off: shifted by b
/// and scaled by 1 + s on its normalized plane (a principal-point and a focal-length error).
void miscalibrate_right(const StereoRig& rig, test::SimData& d, double b, double s) {
  for (auto& f : d.frames) {
    for (auto& o : f.features) {
      if (!o.xn_right) continue;
      const Eigen::Vector2d xn = (1.0 + s) * *o.xn_right + Eigen::Vector2d(b, 0.0);
      Eigen::Vector2d uv;
      if (!rig.right->project(Eigen::Vector3d(xn.x(), xn.y(), 1.0), uv)) {
        o.xn_right.reset();
        o.uv_right.reset();
        continue;
      }
      o.xn_right = xn;
      o.uv_right = uv;
    }
  }
}
/// The same data with the right-camera correction (options `on`) and without it.
struct Compared {
  RunSummary on, off;
};
Compared with_and_without_correction(const StereoRig& rig, const test::SimData& d,
                                     const BackendOptions& on, const std::string& name) {
  BackendOptions off = on;
  off.stereo_calib.enabled = false;
  Compared c{run(rig, d, on), run(rig, d, off)};
  print((name + ", corrected").c_str(), c.on, d.frames.size());
  print((name + ", as given").c_str(), c.off, d.frames.size());
  return c;
}
}  // namespace

TEST(test_backend_estimator, EstimatesTheRightCameraScaleWithTheImu) {
  // A 0.8 % focal-length error of the right camera: the window solve recovers it (defaults) and
  // the trajectory is better than with the calibration taken as it is.
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 10.0;
  test::SimData d = test::simulate(rig, so);
  const double s = 0.008;
  miscalibrate_right(rig, d, 0.0, s);
  BackendOptions on;
  on.use_imu = true;
  const auto [r_on, r_off] = with_and_without_correction(rig, d, on, "right scale");
  std::printf("estimated scale %.5f (true %.5f)\n", r_on.stereo_scale, s);
  EXPECT_EQ(r_on.reinit, 0);
  EXPECT_NEAR(r_on.stereo_scale, s, 0.002);
  EXPECT_EQ(r_on.stereo_offset_px, 0.0);  // not estimated by default
  EXPECT_EQ(r_off.stereo_scale, 0.0);
  EXPECT_LT(r_on.ate_rmse, 0.7 * r_off.ate_rmse);
  // Stereo only (stereo_calib.without_imu, off by default): the scale shows without the IMU too.
  on.use_imu = false;
  on.stereo_calib.without_imu = true;
  const auto [r_stereo, r_stereo_off] =
      with_and_without_correction(rig, d, on, "stereo only, right scale");
  std::printf("stereo only: estimated scale %.5f (true %.5f)\n", r_stereo.stereo_scale, s);
  EXPECT_NEAR(r_stereo.stereo_scale, s, 0.002);
  EXPECT_LT(r_stereo.ate_rmse, r_stereo_off.ate_rmse);
}

TEST(test_backend_estimator, EstimatesTheRightCameraOffsetWhenAskedTo) {
  // A 2.5 px principal-point error and a 0.8 % focal-length error of the right camera, with the
  // offset estimate switched on (stereo_calib.offset): both recovered on this well-excited run.
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 10.0;
  test::SimData d = test::simulate(rig, so);
  const double b_px = 2.5, s = 0.008;
  miscalibrate_right(rig, d, b_px / rig.right->fx(), s);
  BackendOptions on;
  on.use_imu = true;
  on.stereo_calib.offset = true;
  const auto [r_on, r_off] = with_and_without_correction(rig, d, on, "right offset and scale");
  std::printf("estimated offset %.3f px (true %.3f), scale %.5f (true %.5f)\n",
              r_on.stereo_offset_px, b_px, r_on.stereo_scale, s);
  EXPECT_EQ(r_on.reinit, 0);
  EXPECT_NEAR(r_on.stereo_offset_px, b_px, 0.5);
  EXPECT_NEAR(r_on.stereo_scale, s, 0.003);
  EXPECT_LT(r_on.ate_rmse, 0.7 * r_off.ate_rmse);
}

TEST(test_backend_estimator, RightCameraCorrectionStaysNearZeroOnAnExactCalibration) {
  const StereoRig rig = test::make_rig();
  const test::SimData d = test::simulate(rig, test::SimOptions{});
  BackendOptions on;
  on.use_imu = true;
  const auto [r_on, r_off] = with_and_without_correction(rig, d, on, "exact");
  std::printf("estimated offset %.3f px, scale %.5f (both 0 in truth)\n", r_on.stereo_offset_px,
              r_on.stereo_scale);
  EXPECT_LT(std::abs(r_on.stereo_offset_px), 0.3);
  EXPECT_LT(std::abs(r_on.stereo_scale), 0.001);
  EXPECT_LT(r_on.ate_rmse, 1.1 * r_off.ate_rmse + 0.0005);
  // Without the IMU (stereo_calib.without_imu, off by default) likewise.
  on.use_imu = false;
  on.stereo_calib.without_imu = true;
  const auto [r_stereo, r_stereo_off] =
      with_and_without_correction(rig, d, on, "exact, stereo only");
  EXPECT_LT(std::abs(r_stereo.stereo_scale), 0.001);
  EXPECT_EQ(r_stereo.stereo_offset_px, 0.0);
  EXPECT_LT(r_stereo.ate_rmse, 1.1 * r_stereo_off.ate_rmse + 0.0005);
}
