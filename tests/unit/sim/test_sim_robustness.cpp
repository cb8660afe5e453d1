/// The randomised scenarios of `aquaev bench robustness`: the shipped ranges file, deterministic
/// draws that stay inside their ranges and spread over them, exact round trips through
/// scenario.yaml, the SLAM calibration's errors, and strict validation.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/params.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/sim/robustness.hpp"
#include "aquaev/sim/simulator.hpp"

namespace fs = std::filesystem;

namespace aquaev::sim {
namespace {

const fs::path kRangesFile = fs::path(AQUAEV_SOURCE_DIR) / "config" / "robustness.yaml";

double param(const DrawnSequence& d, const std::string& name) {
  for (const auto& [n, v] : d.parameters)
    if (n == name) return v;
  ADD_FAILURE() << "no parameter " << name;
  return std::nan("");
}

TEST(SimRobustness, ShippedRangesFileIsTheDefaultsAndValid) {
  RobustnessRanges r;
  io::load_yaml_file(kRangesFile.string(), r);
  EXPECT_TRUE(r == RobustnessRanges{}) << "config/robustness.yaml and the struct defaults differ";
  EXPECT_NO_THROW(validate(r));
  EXPECT_EQ(r.events.ba_rate_hz.dist, Distribution::kLogUniform);
  EXPECT_EQ(r.duration_s, 20.0);
}

TEST(SimRobustness, TheSameSeedDrawsTheSameSequence) {
  const RobustnessRanges r;
  const DrawnSequence a = draw_sequence(r, 1234), b = draw_sequence(r, 1234);
  EXPECT_TRUE(a.scenario == b.scenario);
  EXPECT_TRUE(a.calibration == b.calibration);
  EXPECT_EQ(a.parameters, b.parameters);
  EXPECT_EQ(a.scenario.seed, 1234);
  EXPECT_EQ(a.scenario.duration_s, 20.0);
  EXPECT_EQ(draw_sequence(r, 1234, 5.0).scenario.duration_s, 5.0);
  const DrawnSequence c = draw_sequence(r, 1235);
  EXPECT_NE(a.parameters, c.parameters);
  // Changing one range leaves the other quantities' draws alone (one stream per quantity).
  RobustnessRanges r2 = r;
  r2.rig.baseline_m = {0.3, 0.4};
  const DrawnSequence d = draw_sequence(r2, 1234);
  EXPECT_NE(d.scenario.rig.baseline_m, a.scenario.rig.baseline_m);
  EXPECT_EQ(d.scenario.rig.left.fx, a.scenario.rig.left.fx);
  EXPECT_EQ(d.scenario.water.light_level, a.scenario.water.light_level);
}

TEST(SimRobustness, DrawsStayInTheirRangesAndSpreadOverThem) {
  const RobustnessRanges r;
  const std::map<std::string, ParamRange> ranges{
      {"camera.left.fx", r.camera.focal_px},
      {"camera.left.k1", r.camera.k1},
      {"camera.right.k1", r.camera.k1},
      {"camera.left.cx_offset_px", r.camera.principal_offset_px},
      {"rig.baseline_m", r.rig.baseline_m},
      {"rig.mount_tilt_deg", r.rig.mount_tilt_deg},
      {"water.light_level", r.water.light_level},
      {"motion.speed_mps", r.motion.speed_mps},
      {"motion.start_hover_s", r.motion.start_hover_s},
      {"motion.stops", r.motion.stops},
      {"events.ba_rate_hz", r.events.ba_rate_hz},
      {"events.hot_pixels", r.events.hot_pixels},
      {"imu.initial_acc_bias", r.imu.initial_acc_bias},
      {"imu.initial_gyro_bias", r.imu.initial_gyro_bias},
      {"calibration_error.left.focal_rel", r.calibration_error.focal_rel},
  };
  std::map<std::string, std::vector<double>> seen;
  std::vector<int> shapes(4, 0);
  for (std::int64_t seed = 1; seed <= 300; ++seed) {
    const DrawnSequence d = draw_sequence(r, seed);
    for (const auto& [name, range] : ranges) {
      const double v = param(d, name);
      EXPECT_GE(v, range.min) << name << " seed " << seed;
      EXPECT_LE(v, range.max) << name << " seed " << seed;
      seen[name].push_back(v);
    }
    // The scenario holds the recorded values.
    const Scenario& s = d.scenario;
    EXPECT_EQ(s.rig.left.fx, param(d, "camera.left.fx"));
    EXPECT_EQ(s.rig.baseline_m, param(d, "rig.baseline_m"));
    EXPECT_EQ(s.events.hot_pixels, static_cast<int>(param(d, "events.hot_pixels")));
    EXPECT_EQ(s.motion.stops, static_cast<int>(param(d, "motion.stops")));
    EXPECT_EQ(s.motion.stop_duration_s, (std::vector<double>{1.0, 3.0}));
    EXPECT_EQ(s.rig.left.width, 346);
    EXPECT_NEAR(std::hypot(s.rig.cl_rpy_deg[0], s.rig.cl_rpy_deg[1]),
                param(d, "rig.mount_tilt_deg"), 1e-8);
    const double ba_at_light =
        s.events.ba_rate_hz * std::pow(s.water.light_level, -s.events.ba_light_exponent);
    EXPECT_NEAR(param(d, "events.ba_rate_at_light_hz"), ba_at_light, 1e-8 * ba_at_light);
    ++shapes[static_cast<int>(param(d, "motion.shape"))];
  }
  for (const auto& [name, values] : seen) {
    const ParamRange& range = ranges.at(name);
    const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
    EXPECT_LT(*lo - range.min, 0.1 * (range.max - range.min)) << name;
    EXPECT_GT(*hi - range.min, 0.9 * (range.max - range.min)) << name;
  }
  // Integers take every value; the log-uniform median is near the geometric mean.
  for (int k = 0; k <= 20; ++k) {
    const auto& hp = seen["events.hot_pixels"];
    EXPECT_NE(std::find(hp.begin(), hp.end(), k), hp.end()) << "hot pixels " << k;
  }
  auto ba = seen["events.ba_rate_hz"];
  std::nth_element(ba.begin(), ba.begin() + 150, ba.end());
  EXPECT_NEAR(std::log(ba[150]), std::log(std::sqrt(0.05 * 0.5)), 0.25);
  for (int k = 0; k < 4; ++k) EXPECT_GT(shapes[k], 45) << "shape " << k;
}

TEST(SimRobustness, DrawnScenarioSurvivesScenarioYamlExactly) {
  for (std::int64_t seed : {3, 77, 4321}) {
    const DrawnSequence d = draw_sequence(RobustnessRanges{}, seed);
    for (const Scenario* s : {&d.scenario, &d.calibration}) {
      std::ostringstream text;
      Scenario copy = *s;
      params::print_yaml(text, copy);
      Scenario back;
      io::load_yaml_string(text.str(), back);
      EXPECT_TRUE(back == *s) << "seed " << seed << "\n" << text.str();
    }
  }
}

TEST(SimRobustness, CalibrationErrorsAreTheDrawnOnesAndOnlyThose) {
  const DrawnSequence d = draw_sequence(RobustnessRanges{}, 99);
  const Scenario &s = d.scenario, &c = d.calibration;
  const double fl = param(d, "calibration_error.left.focal_rel");
  EXPECT_NEAR(c.rig.left.fx, s.rig.left.fx * (1 + fl), 1e-7);
  EXPECT_NEAR(c.rig.left.fy, s.rig.left.fy * (1 + fl), 1e-7);
  EXPECT_NEAR(c.rig.right.cx - s.rig.right.cx, param(d, "calibration_error.right.cx_px"), 1e-7);
  EXPECT_NEAR(c.rig.cl_rpy_deg[2] - s.rig.cl_rpy_deg[2],
              param(d, "calibration_error.extrinsic_yaw_deg"), 1e-7);
  EXPECT_NEAR(c.rig.right_rpy_deg[0] - s.rig.right_rpy_deg[0],
              param(d, "calibration_error.stereo_roll_deg"), 1e-7);
  // Everything but the rig's intrinsics and rotations is the simulated truth.
  Scenario c2 = c;
  c2.rig = s.rig;
  EXPECT_TRUE(c2 == s);
  EXPECT_EQ(c.rig.baseline_m, s.rig.baseline_m);
  EXPECT_EQ(c.rig.left.distortion, s.rig.left.distortion);
  // Zero error ranges give the true calibration.
  RobustnessRanges exact;
  exact.calibration_error = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
  const DrawnSequence e = draw_sequence(exact, 99);
  EXPECT_TRUE(e.calibration == e.scenario);
  EXPECT_TRUE(e.scenario == d.scenario);  // the errors do not change the simulated sequence
}

TEST(SimRobustness, BadRangesAreConfigErrorsNamingTheKey) {
  auto message = [](const std::string& yaml) {
    try {
      RobustnessRanges r;
      io::load_yaml_string(yaml, r);
      validate(r);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("camera:\n  focal_px: {min: 400, max: 300}\n").find("camera.focal_px"),
            std::string::npos);
  EXPECT_NE(message("events:\n  ba_rate_hz: {min: 0, max: 1, dist: log_uniform}\n")
                .find("events.ba_rate_hz"),
            std::string::npos);
  EXPECT_NE(message("motion:\n  stops: {min: 0, max: 2.5}\n").find("motion.stops"),
            std::string::npos);
  EXPECT_NE(
      message("motion:\n  shape: {line: 0, loop: 0, cross: 0, free: 0}\n").find("motion.shape"),
      std::string::npos);
  EXPECT_NE(message("camera:\n  focal: {min: 1, max: 2}\n").find("focal"), std::string::npos);
  EXPECT_NE(message("water:\n  light_level: {min: 0.2, max: 1, dist: gauss}\n").find("dist"),
            std::string::npos);
  EXPECT_EQ(message("water:\n  light_level: {min: 0.5, max: 0.5}\n"), "");
}

TEST(SimRobustness, ADrawnSequenceSimulatesWithItsStops) {
  RobustnessRanges r;
  r.motion.stops = {2, 2};
  r.motion.start_hover_s = {1.0, 1.0};
  r.events.hot_pixels = {5, 5};
  DrawnSequence d = draw_sequence(r, 5);
  d.scenario.scene.texture_px = 1024;  // fast: the first packets only
  d.scenario.threads = 1;
  Simulator sim(d.scenario);
  EXPECT_EQ(sim.trajectory().stops().size(), 2u);
  EXPECT_EQ(sim.trajectory().start_hover_s(), 1.0);
  EXPECT_EQ(sim.event_camera(kLeft).hot_pixels().size(), 5u);
  std::uint64_t events = 0;
  for (int k = 0; k < 3; ++k) events += sim.next_packet()->left.size();
  EXPECT_GT(events, 0u);  // noise and caustics while hovering
  EXPECT_EQ(sim.state_at(sim.packet_time(3)).v_w.norm(), 0.0);
}

}  // namespace
}  // namespace aquaev::sim
