/// Properties of the simulator: no events without change, ESIM's threshold-sum check, stereo
/// geometry, IMU consistency with the trajectory, determinism.

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "aquaev/core/time.hpp"
#include "aquaev/sim/simulator.hpp"

#include "imu_integration.hpp"

namespace aquaev::sim {
namespace {

/// A small, fast scenario: 1024^2 texture at 6 mm, the default rig and motion.
Scenario small_scenario() {
  Scenario s;
  s.scene.texture_px = 1024;
  s.scene.texel_m = 0.006;
  s.duration_s = 0.2;
  s.threads = 1;
  return s;
}

TEST(SimStatic, NoNoiseNoCausticsGivesZeroEvents) {
  Scenario s = without_noise(small_scenario());
  s.motion.still = true;
  s.water.caustic_amplitude = 0.0;
  Simulator sim(s);
  std::uint64_t n = 0;
  int packets = 0;
  while (auto p = sim.next_packet()) {
    n += p->left.size() + p->right.size();
    ++packets;
  }
  EXPECT_EQ(packets, 12);
  EXPECT_EQ(n, 0u);
}

TEST(SimStatic, CausticsMakeEventsWithAStillCamera) {
  Scenario s = without_noise(small_scenario());
  s.motion.still = true;
  s.water.caustic_amplitude = 0.4;
  s.water.caustic_speed_mps = 0.2;
  Simulator sim(s);
  std::uint64_t n = 0;
  while (auto p = sim.next_packet()) n += p->left.size();
  EXPECT_GT(n, 1000u);
}

TEST(SimStatic, NoiseAloneGivesTheConfiguredRate) {
  Scenario s = small_scenario();
  s.motion.still = true;
  s.water.caustic_amplitude = 0.0;
  s.events.hot_pixel_fraction = 0.0;
  s.events.ba_rate_hz = 5.0;
  s.duration_s = 1.0;
  Simulator sim(s);
  std::uint64_t n = 0;
  while (auto p = sim.next_packet()) n += p->left.size();
  const double expected = sim.event_camera(kLeft).ba_rate_hz() * 346 * 260;  // 1 s
  EXPECT_NEAR(static_cast<double>(n), expected, 5.0 * std::sqrt(expected));
}

TEST(SimEvents, SignedThresholdSumFollowsLogIntensity) {
  // ESIM's check: with noise and refractory off, sum(polarity * C) of a pixel's events equals its
  // log-intensity change up to less than one threshold (the reference stays within C of L).
  Scenario s = without_noise(small_scenario());
  s.events.refractory_us = 0.0;
  s.motion.speed_mps = 0.5;
  s.duration_s = 0.25;
  Simulator sim(s);
  std::vector<float> L0, L1;
  sim.render_log_intensity(kLeft, sim.start_ns(), L0);
  std::vector<double> sum(L0.size(), 0.0);
  const auto& ec = sim.event_camera(kLeft);
  std::uint64_t n = 0;
  TimeNs last_t = 0;
  while (auto p = sim.next_packet()) {
    for (const auto& e : p->left) {
      const std::size_t i = static_cast<std::size_t>(e.y) * 346 + e.x;
      sum[i] += e.polarity ? ec.threshold_on()[i] : -ec.threshold_off()[i];
      ASSERT_GE(e.t_ns, last_t);  // sorted
      last_t = e.t_ns;
      ++n;
    }
  }
  sim.render_log_intensity(kLeft, sim.end_ns(), L1);
  ASSERT_GT(n, 10000u);
  int bad = 0;
  for (std::size_t i = 0; i < L0.size(); ++i) {
    const double change = static_cast<double>(L1[i]) - L0[i];
    const double c = std::max(ec.threshold_on()[i], ec.threshold_off()[i]);
    if (std::abs(sum[i] - change) >= c + 1e-5) ++bad;
  }
  EXPECT_EQ(bad, 0);
}

TEST(SimEvents, TimestampsLieInTheirPacketInterval) {
  Scenario s = small_scenario();
  s.motion.speed_mps = 0.4;
  Simulator sim(s);
  TimeNs prev = sim.start_ns();
  while (auto p = sim.next_packet()) {
    for (const auto* arr : {&p->left, &p->right}) {
      for (const auto& e : *arr) {
        ASSERT_GT(e.t_ns, prev);
        ASSERT_LE(e.t_ns, p->t_ref_ns);
        ASSERT_LT(e.x, 346);
        ASSERT_LT(e.y, 260);
      }
    }
    prev = p->t_ref_ns;
  }
}

/// Normalised cross-correlation of two patches.
double ncc(const std::vector<float>& a, const std::vector<float>& b, int w, int ua, int va, int ub,
           int vb, int r) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  int n = 0;
  for (int dv = -r; dv <= r; ++dv) {
    for (int du = -r; du <= r; ++du) {
      const double x = a[static_cast<std::size_t>(va + dv) * w + ua + du];
      const double y = b[static_cast<std::size_t>(vb + dv) * w + ub + du];
      sa += x;
      sb += y;
      saa += x * x;
      sbb += y * y;
      sab += x * y;
      ++n;
    }
  }
  const double cov = sab - sa * sb / n, va2 = saa - sa * sa / n, vb2 = sbb - sb * sb / n;
  return cov / std::sqrt(std::max(1e-12, va2 * vb2));
}

TEST(SimStereo, DisparityEqualsFocalTimesBaselineOverDepth) {
  Scenario s = without_noise(small_scenario());
  s.scene.texture_px = 2048;
  s.scene.texel_m = 0.003;
  s.scene.p_coral = 0.0;  // unambiguous texture for the NCC search
  s.scene.p_cloth = 0.0;
  s.scene.checkerboards = 0;
  s.scene.tag_boards = 0;
  s.scene.relief_m = 0.0;
  s.rig.left.distortion = {};
  s.rig.right = s.rig.left;
  s.rig.right_rpy_deg = {0, 0, 0};
  s.rig.cl_rpy_deg = {0, 0, 0};
  s.motion.still = true;
  s.motion.tilt_amplitude_deg = 0.0;
  s.water.caustic_amplitude = 0.0;
  Simulator sim(s);
  const TimeNs t = sim.start_ns();
  std::vector<float> L, R;
  sim.render_log_intensity(kLeft, t, L);
  sim.render_log_intensity(kRight, t, R);
  const double f = s.rig.left.fx, b = s.rig.baseline_m;
  int checked = 0;
  for (int v = 40; v <= 220; v += 30) {
    for (int u = 110; u <= 320; u += 30) {
      const auto z = sim.depth_at(kLeft, t, Eigen::Vector2d(u, v));
      ASSERT_TRUE(z.has_value());
      const double d_true = f * b / *z;
      // Geometry: the left pixel's floor point projects into the right camera d_true to the left.
      const auto p_w = sim.floor_point(kLeft, t, Eigen::Vector2d(u, v));
      Eigen::Vector2d uv_r;
      ASSERT_TRUE(sim.camera(kRight).project(sim.T_w_c(kRight, t).inverse() * *p_w, uv_r));
      EXPECT_NEAR(u - uv_r.x(), d_true, 1e-6);
      EXPECT_NEAR(v - uv_r.y(), 0.0, 1e-6);
      // Images: NCC along the row, sub-pixel by a parabola through the best three scores.
      const int r = 7;
      double best = -2;
      int best_d = 0;
      std::vector<double> score(100, -2);
      for (int d = 15; d < 90 && u - d - r >= 0; ++d) {
        score[static_cast<std::size_t>(d)] = ncc(L, R, 346, u, v, u - d, v, r);
        if (score[static_cast<std::size_t>(d)] > best) {
          best = score[static_cast<std::size_t>(d)];
          best_d = d;
        }
      }
      if (best < 0.8 || best_d <= 15 || best_d >= 89) continue;  // textureless patch
      const double sm = score[static_cast<std::size_t>(best_d - 1)], s0 = best,
                   sp = score[static_cast<std::size_t>(best_d + 1)];
      const double d_meas = best_d + 0.5 * (sm - sp) / (sm - 2 * s0 + sp);
      EXPECT_NEAR(d_meas, d_true, 0.5) << "pixel " << u << "," << v;
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
}

TEST(SimImu, IdealImuMatchesNumericalDerivativesOfTheTrajectory) {
  for (Shape shape : {Shape::kLine, Shape::kLoop, Shape::kCross, Shape::kFree}) {
    MotionOptions m;
    m.shape = shape;
    m.speed_mps = 0.8;
    m.speed_variation = 0.9;
    m.yaw_amplitude_deg = 60;
    m.tilt_amplitude_deg = 10;
    Trajectory traj(m, 3);
    for (double t : {0.3, 1.7, 4.2, 9.9}) {
      const double h = 1e-5;
      const BodyState s = traj.at(t), sp = traj.at(t + h), sm = traj.at(t - h);
      EXPECT_NEAR((sp.p_w - sm.p_w).norm() / (2 * h), s.v_w.norm(), 1e-6);
      EXPECT_LT(((sp.p_w - sm.p_w) / (2 * h) - s.v_w).norm(), 1e-6);
      EXPECT_LT(((sp.v_w - sm.v_w) / (2 * h) - s.a_w).norm(), 1e-5);
      // omega_b^ = R^T dR/dt
      const Eigen::Matrix3d W = s.R_w_b.transpose() * (sp.R_w_b - sm.R_w_b) / (2 * h);
      const Eigen::Vector3d w_num(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)),
                                  0.5 * (W(1, 0) - W(0, 1)));
      EXPECT_LT((w_num - s.omega_b).norm(), 1e-6);
      const ImuSample imu = ideal_imu(s, 9.81, 0);
      EXPECT_LT((s.R_w_b * imu.acc - (s.a_w + Eigen::Vector3d(0, 0, 9.81))).norm(), 1e-9);
    }
  }
}

/// Integrates IMU samples (bias-corrected with the true initial bias) from the true initial state
/// for `seconds`; returns the position and rotation errors at the end.
std::pair<double, double> integrate_error(Simulator& sim, double seconds) {
  std::vector<ImuSample> imu;
  while (auto p = sim.next_packet()) {
    for (const auto& m : p->imu) imu.push_back(m);
    if (!imu.empty() && imu.back().t_ns - imu.front().t_ns >= from_seconds(seconds)) break;
  }
  while (imu.back().t_ns - imu.front().t_ns > from_seconds(seconds)) imu.pop_back();
  const BodyState end =
      testing::integrate_imu(imu, sim.state_at(imu.front().t_ns), sim.imu_biases().front().acc,
                             sim.imu_biases().front().gyro, sim.scenario().imu.gravity);
  const BodyState s1 = sim.state_at(imu.back().t_ns);
  const double rot = Eigen::AngleAxisd(s1.R_w_b.transpose() * end.R_w_b).angle();
  return {(end.p_w - s1.p_w).norm(), rot};
}

TEST(SimImu, NoiseFreeIntegrationFollowsTheTrajectory) {
  Scenario s = without_noise(small_scenario());
  s.duration_s = 1.1;
  s.motion.speed_mps = 0.8;
  s.motion.yaw_amplitude_deg = 60;
  s.motion.yaw_period_s = 4;
  s.events.max_render_interval_ms = 20;  // IMU only: few renders
  s.events.max_pixel_motion_px = 5.0;
  Simulator sim(s);
  const auto [dp, dr] = integrate_error(sim, 1.0);
  EXPECT_LT(dp, 1e-4);  // midpoint scheme at 1 kHz
  EXPECT_LT(dr, 1e-6);
}

TEST(SimImu, NoisyIntegrationStaysWithinTheNoiseModelBound) {
  // Over T = 1 s from the true state and initial bias, the position error has variance
  //   sa^2 T^3/3 + sba^2 T^5/20 + g^2 (sg^2 T^3/3 + sbg^2 T^5/20)
  // (white noise integrated twice; bias random walk integrated three times; attitude error from
  // the gyro tilting gravity), and the attitude error sg^2 T + sbg^2 T^3/3 per axis. We accept
  // 5 sigma of the 3-D norm (sqrt(3) sigma per axis) plus the 1e-4 m scheme error.
  Scenario s = small_scenario();
  s.duration_s = 1.1;
  s.events.max_render_interval_ms = 20;
  s.events.max_pixel_motion_px = 5.0;
  const double T = 1.0, g = s.imu.gravity;
  const auto& o = s.imu;
  const double var_p = o.acc_noise_density * o.acc_noise_density * T * T * T / 3 +
                       o.acc_random_walk * o.acc_random_walk * std::pow(T, 5) / 20 +
                       g * g *
                           (o.gyro_noise_density * o.gyro_noise_density * T * T * T / 3 +
                            o.gyro_random_walk * o.gyro_random_walk * std::pow(T, 5) / 20);
  const double var_r = o.gyro_noise_density * o.gyro_noise_density * T +
                       o.gyro_random_walk * o.gyro_random_walk * T * T * T / 3;
  const double bound_p = 5 * std::sqrt(3 * var_p) + 1e-4;
  const double bound_r = 5 * std::sqrt(3 * var_r) + 1e-6;
  int over = 0;
  for (std::int64_t seed = 1; seed <= 4; ++seed) {
    s.seed = seed;
    Simulator sim(s);
    const auto [dp, dr] = integrate_error(sim, 1.0);
    EXPECT_LT(dp, bound_p) << "seed " << seed;
    EXPECT_LT(dr, bound_r) << "seed " << seed;
    // The noise is really there: errors are not all negligible.
    if (dp > 0.05 * bound_p) ++over;
  }
  EXPECT_GE(over, 1);
}

TEST(SimDeterminism, SameSeedSameOutputAnyThreadCount) {
  Scenario s = small_scenario();
  s.motion.speed_mps = 0.4;
  s.duration_s = 0.1;
  Simulator a(s);
  s.threads = 2;
  Simulator b(s);
  s.seed = 99;
  Simulator c(s);
  bool differs = false;
  while (auto pa = a.next_packet()) {
    auto pb = b.next_packet();
    auto pc = c.next_packet();
    ASSERT_TRUE(pb && pc);
    EXPECT_TRUE(*pa == *pb);
    if (!(pa->left == pc->left)) differs = true;
  }
  EXPECT_TRUE(differs);
  EXPECT_GT(a.stats().events[0], 0u);
}

TEST(SimRig, RigFollowsTheScenario) {
  Scenario s = small_scenario();
  s.rig.baseline_m = 0.12;
  const StereoRig rig = make_rig(s);
  EXPECT_NEAR(rig.baseline(), 0.12, 1e-12);
  // Downward facing: the left camera's optical axis is about -z of the body.
  const Eigen::Vector3d z_b = rig.T_b_cl.linear().col(2);
  EXPECT_LT(z_b.z(), -0.99);
  EXPECT_EQ(rig.left->width(), 346);
  EXPECT_EQ(rig.right->height(), 260);
}

TEST(SimScene, TextureHasEveryMaterialAndTheCoralsRepeat) {
  Scenario s;
  s.scene.p_sand = s.scene.p_cobble = s.scene.p_coral = s.scene.p_cloth = 0.25;
  FloorScene scene(s.scene, s.water, 5);
  std::array<int, 6> count{};
  for (auto m : scene.material_map()) ++count[static_cast<int>(m)];
  for (int k = 0; k < 6; ++k) EXPECT_GT(count[k], 1000) << "material " << k;
  // Find a coral texel and check the albedo repeats one period away along x and y.
  const double P = s.scene.coral_period_m;
  int checked = 0;
  for (double y = -2.0; y < 2.0 && checked < 50; y += 0.037) {
    for (double x = -2.0; x < 2.0 && checked < 50; x += 0.041) {
      if (scene.material(x, y) != Material::kCoral ||
          scene.material(x + P, y) != Material::kCoral ||
          scene.material(x, y + P) != Material::kCoral) {
        continue;
      }
      EXPECT_NEAR(scene.albedo(x + P, y), scene.albedo(x, y), 0.06);
      EXPECT_NEAR(scene.albedo(x, y + P), scene.albedo(x, y), 0.06);
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
}

TEST(SimRender, FastLogIsAccurate) {
  for (float x = 1e-3f; x < 20.0f; x *= 1.01f) EXPECT_NEAR(fast_log(x), std::log(x), 1e-5);
}

}  // namespace
}  // namespace aquaev::sim
