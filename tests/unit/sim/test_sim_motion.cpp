/// The motion options added for the robustness benchmark (start hover, full stops) and the
/// guarantee that scenarios which do not use them are unchanged bit for bit.

#include <cmath>
#include <cstdint>
#include <cstring>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/sim/simulator.hpp"

#include "imu_integration.hpp"

namespace aquaev::sim {
namespace {

/// FNV-1a over the bytes of every event, IMU sample and ground-truth pose of a packet.
struct Fnv {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= c[i];
      h *= 0x100000001b3ULL;
    }
  }
  void f64(double v) { bytes(&v, sizeof v); }
  void i64(std::int64_t v) { bytes(&v, sizeof v); }
  void packet(const StereoEventPacket& p) {
    i64(p.t_ref_ns);
    for (const auto* arr : {&p.left, &p.right}) {
      for (const auto& e : *arr) {
        i64(e.t_ns);
        i64(e.x);
        i64(e.y);
        i64(e.polarity ? 1 : 0);
      }
    }
    for (const auto& m : p.imu) {
      i64(m.t_ns);
      for (int k = 0; k < 3; ++k) f64(m.acc[k]);
      for (int k = 0; k < 3; ++k) f64(m.gyro[k]);
    }
    for (const auto& g : p.ground_truth) {
      i64(g.t_ns);
      for (int k = 0; k < 3; ++k) f64(g.p_w_b[k]);
      f64(g.q_w_b.w());
      f64(g.q_w_b.x());
      f64(g.q_w_b.y());
      f64(g.q_w_b.z());
    }
  }
};

TEST(SimMotion, DefaultScenarioPacketsAreUnchanged) {
  // Golden values recorded with the simulator of commit b9ed140 (before the hover, stop and
  // hot-pixel-count options existed; release build, x86-64 glibc): a scenario that leaves the new
  // options at their defaults must give the same packets bit for bit (the suite's recorded results
  // depend on it). Another libm may round sin/exp differently; re-record at b9ed140 there.
  Scenario s;
  s.scene.texture_px = 1024;
  s.scene.texel_m = 0.006;
  s.duration_s = 0.05;
  s.threads = 1;
  s.motion.speed_mps = 0.4;
  for (int variant = 0; variant < 2; ++variant) {
    if (variant == 1) {  // the other trajectory code paths and more hot pixels
      s.motion.shape = Shape::kFree;
      s.motion.speed_variation = 1.0;
      s.events.hot_pixel_fraction = 1e-3;
      s.seed = 5;
    }
    Simulator sim(s);
    Fnv fnv;
    std::uint64_t events = 0;
    while (auto p = sim.next_packet()) {
      fnv.packet(*p);
      events += p->left.size() + p->right.size();
    }
    const std::uint64_t want_events[2] = {55999, 29276};
    const std::uint64_t want_hash[2] = {0x161b96bfdfc2b1aeULL, 0xfdedc0baba914905ULL};
    EXPECT_EQ(events, want_events[variant]) << "variant " << variant;
    EXPECT_EQ(fnv.h, want_hash[variant]) << "variant " << variant;
  }
}

MotionOptions stop_and_go() {
  MotionOptions m;
  m.shape = Shape::kFree;
  m.speed_mps = 0.3;
  m.speed_variation = 0.5;
  m.yaw_amplitude_deg = 30;
  m.tilt_amplitude_deg = 4;
  m.start_hover_s = 1.5;
  m.stops = 3;
  m.stop_duration_s = {1.0, 3.0};
  m.stop_ramp_s = 0.8;
  return m;
}

TEST(SimMotion, StopsArePlacedInsideTheSequenceWithMotionBetween) {
  const double duration = 20.0;
  const Trajectory traj(stop_and_go(), 11, duration);
  ASSERT_EQ(traj.stops().size(), 3u);
  EXPECT_EQ(traj.start_hover_s(), 1.5);
  double moving_from = 1.5 + 0.8;  // end of the hover's acceleration
  for (const Stop& st : traj.stops()) {
    EXPECT_GE(st.t_go - st.t_stop, 1.0);
    EXPECT_LE(st.t_go - st.t_stop, 3.0);
    EXPECT_GE(st.t_stop - 0.8 - moving_from, 1.0 - 1e-9);  // >= 1 s of full motion before it
    moving_from = st.t_go + 0.8;
  }
  EXPECT_LE(moving_from + 1.0, duration + 1e-9);
  // Different seeds place them differently.
  const Trajectory other(stop_and_go(), 12, duration);
  EXPECT_NE(other.stops().front().t_stop, traj.stops().front().t_stop);
}

TEST(SimMotion, StopsThatDoNotFitAreLeftOutAndTheDurationIsRequired) {
  MotionOptions m = stop_and_go();
  m.stops = 10;
  m.stop_duration_s = {3.0, 3.0};
  const Trajectory traj(m, 1, 12.0);  // 2.3 s hover + n (3 + 1.6 + 1) s + 1 s must fit in 12 s
  EXPECT_EQ(traj.stops().size(), 1u);
  EXPECT_THROW(Trajectory(m, 1), ConfigError);  // no duration: stops cannot be placed
  m.stop_duration_s = {3.0, 1.0};
  EXPECT_THROW(Trajectory(m, 1, 12.0), ConfigError);
}

TEST(SimMotion, TheRobotStandsExactlyStillDuringHoverAndStops) {
  const Trajectory traj(stop_and_go(), 11, 20.0);
  std::vector<std::pair<double, double>> still{{0.0, traj.start_hover_s()}};
  for (const Stop& st : traj.stops()) still.emplace_back(st.t_stop, st.t_go);
  for (const auto& [a, b] : still) {
    const BodyState s0 = traj.at(a);
    for (int k = 0; k <= 50; ++k) {
      const double t = a + (b - a) * k / 50.0;
      const BodyState s = traj.at(t);
      EXPECT_EQ(s.v_w.norm(), 0.0) << "t " << t;
      EXPECT_EQ(s.a_w.norm(), 0.0) << "t " << t;
      EXPECT_EQ(s.omega_b.norm(), 0.0) << "t " << t;
      EXPECT_EQ((s.p_w - s0.p_w).norm(), 0.0) << "t " << t;
      EXPECT_EQ((s.R_w_b - s0.R_w_b).norm(), 0.0) << "t " << t;
    }
    // It moves again once the ramp is over (and before it started, for the stops).
    EXPECT_GT(traj.at(b + 0.9).v_w.norm(), 0.01);
    if (a > 0) {
      EXPECT_GT(traj.at(a - 0.9).v_w.norm(), 0.01);
    }
  }
}

TEST(SimMotion, RampsAreSmoothAndTheDerivativesExact) {
  const Trajectory traj(stop_and_go(), 11, 20.0);
  std::vector<double> times{traj.start_hover_s() + 0.1, traj.start_hover_s() + 0.5};
  for (const Stop& st : traj.stops()) {
    for (double f : {0.1, 0.5, 0.9}) {
      times.push_back(st.t_stop - 0.8 * f);  // decelerating
      times.push_back(st.t_go + 0.8 * f);    // accelerating
    }
  }
  for (double t : times) {
    const double h = 1e-5;
    const BodyState s = traj.at(t), sp = traj.at(t + h), sm = traj.at(t - h);
    EXPECT_LT(((sp.p_w - sm.p_w) / (2 * h) - s.v_w).norm(), 1e-6) << "t " << t;
    EXPECT_LT(((sp.v_w - sm.v_w) / (2 * h) - s.a_w).norm(), 1e-5) << "t " << t;
    const Eigen::Matrix3d W = s.R_w_b.transpose() * (sp.R_w_b - sm.R_w_b) / (2 * h);
    const Eigen::Vector3d w_num(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)),
                                0.5 * (W(1, 0) - W(0, 1)));
    EXPECT_LT((w_num - s.omega_b).norm(), 1e-6) << "t " << t;
  }
  // The clock's rate falls continuously to 0 and is C1 at the ramp ends (no jump in acceleration).
  const Stop& st = traj.stops().front();
  for (double edge : {st.t_stop - 0.8, st.t_stop, st.t_go, st.t_go + 0.8}) {
    const auto lo = traj.clock(edge - 1e-7), hi = traj.clock(edge + 1e-7);
    EXPECT_NEAR(lo[1], hi[1], 1e-6);
    EXPECT_NEAR(lo[2], hi[2], 1e-5);
  }
}

TEST(SimMotion, ImuAgreesWithTheGroundTruthAcrossAStop) {
  Scenario s = without_noise(Scenario{});
  s.scene.texture_px = 1024;
  s.scene.texel_m = 0.006;
  s.threads = 1;
  s.duration_s = 8.0;
  s.motion = stop_and_go();
  s.motion.start_hover_s = 0.0;
  s.motion.stops = 1;
  s.events.max_render_interval_ms = 200;  // IMU only: few renders
  s.events.max_pixel_motion_px = 5.0;
  s.events.min_render_interval_us = 100000;
  s.imu.initial_acc_bias = 0.05;  // a turn-on bias, known to the integration below
  s.imu.initial_gyro_bias = 0.01;
  Simulator sim(s);
  ASSERT_EQ(sim.trajectory().stops().size(), 1u);
  const Stop st = sim.trajectory().stops().front();
  std::vector<ImuSample> imu;
  while (auto p = sim.next_packet())
    for (const auto& m : p->imu) imu.push_back(m);
  const Eigen::Vector3d ba = sim.imu_biases().front().acc, bg = sim.imu_biases().front().gyro;
  ASSERT_GT(ba.norm(), 0.0);
  // While standing: the accelerometer reads gravity (plus bias) and the gyro only its bias.
  int standing = 0;
  for (const auto& m : imu) {
    const double t = to_seconds(m.t_ns - sim.start_ns());
    if (t < st.t_stop || t > st.t_go) continue;
    const BodyState b = sim.state_at(m.t_ns);
    EXPECT_LT((m.acc - ba - b.R_w_b.transpose() * Eigen::Vector3d(0, 0, 9.81)).norm(), 1e-9);
    EXPECT_LT((m.gyro - bg).norm(), 1e-12);
    ++standing;
  }
  EXPECT_GT(standing, 900);
  // Integrating through the deceleration, the stop and the acceleration follows the trajectory.
  std::vector<ImuSample> window;
  for (const auto& m : imu) {
    const double t = to_seconds(m.t_ns - sim.start_ns());
    if (t >= st.t_stop - 1.0 && t <= st.t_go + 1.0) window.push_back(m);
  }
  const BodyState end =
      testing::integrate_imu(window, sim.state_at(window.front().t_ns), ba, bg, s.imu.gravity);
  const BodyState truth = sim.state_at(window.back().t_ns);
  const double seconds = to_seconds(window.back().t_ns - window.front().t_ns);
  EXPECT_GT(seconds, 3.0);
  EXPECT_LT((end.p_w - truth.p_w).norm(), 1e-4);  // measured 3.6e-6 m over 5 s
  EXPECT_LT(Eigen::AngleAxisd(truth.R_w_b.transpose() * end.R_w_b).angle(), 1e-6);
}

TEST(SimMotion, HotPixelCountOverridesTheFraction) {
  Scenario s;
  s.scene.texture_px = 1024;
  s.scene.texel_m = 0.006;
  s.duration_s = 0.05;
  s.threads = 1;
  s.events.hot_pixels = 7;
  Simulator a(s);
  EXPECT_EQ(a.event_camera(kLeft).hot_pixels().size(), 7u);
  EXPECT_EQ(a.event_camera(kRight).hot_pixels().size(), 7u);
  s.events.hot_pixels = -1;  // the fraction: 5e-5 of 346 x 260 = 4.5 -> 4
  Simulator b(s);
  EXPECT_EQ(b.event_camera(kLeft).hot_pixels().size(), 4u);
  s.events.hot_pixels = 0;
  s.events.hot_pixel_fraction = 0.01;
  Simulator c(s);
  EXPECT_TRUE(c.event_camera(kLeft).hot_pixels().empty());
}

}  // namespace
}  // namespace aquaev::sim
