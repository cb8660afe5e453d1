/// Scenario files and the dataset writer: every shipped scenario loads, bad input is a clear error,
/// the written files agree with each other, and the same seed gives the same bytes.

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "aquaev/core/error.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/simulator_source.hpp"

namespace fs = std::filesystem;

namespace aquaev::sim {
namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("aquaev_test_sim_" + name);
  fs::remove_all(d);
  return d;
}

TEST(SimScenarios, EveryShippedScenarioLoads) {
  const auto names = list_scenarios();
  ASSERT_GE(names.size(), 11u);
  for (int k = 1; k <= 10; ++k) {
    const std::string n = k < 10 ? "uwe-sim/S0" + std::to_string(k) : "uwe-sim/S10";
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
  for (const auto& n : names) {
    const Scenario s = load_scenario(n);
    EXPECT_FALSE(s.difficulty.empty()) << n;
    if (n.rfind("uwe-sim/", 0) == 0) {
      EXPECT_GE(s.duration_s, 20.0) << n;
      EXPECT_LE(s.duration_s, 40.0) << n;
    }
  }
  EXPECT_LE(load_scenario("smoke").duration_s, 5.0);
}

TEST(SimScenarios, UnknownNameListsTheAvailableOnes) {
  try {
    (void)load_scenario("no-such-scenario");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("uwe-sim/S05"), std::string::npos) << e.what();
  }
}

TEST(SimScenarios, BadKeyIsAConfigErrorNamingIt) {
  const fs::path d = temp_dir("badkey");
  fs::create_directories(d);
  std::ofstream(d / "bad.yaml") << "motion:\n  sped_mps: 1.0\n";
  EXPECT_THROW((void)load_scenario((d / "bad.yaml").string()), ConfigError);
  std::ofstream(d / "range.yaml") << "rig:\n  baseline_m: -1.0\n";
  try {
    (void)load_scenario((d / "range.yaml").string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("baseline_m"), std::string::npos) << e.what();
  }
}

Scenario tiny_smoke() {
  Scenario s = load_scenario("smoke");
  s.duration_s = 0.25;
  s.scene.texture_px = 1024;
  s.scene.texel_m = 0.006;
  return s;
}

TEST(SimDataset, WritesConsistentFiles) {
  const fs::path d = temp_dir("write");
  Simulator sim(tiny_smoke());
  const DatasetInfo info = write_dataset(sim, d);
  for (const char* f : {"gt.tum", "info.json", "scenario.yaml", "calibration/camchain-imucam.yaml",
                        "calibration/imu.yaml"}) {
    EXPECT_TRUE(fs::exists(d / f)) << f;
  }
  const auto j = nlohmann::json::parse(slurp(d / "info.json"));
  EXPECT_EQ(j["events"]["left"].get<std::uint64_t>(), info.events_left);
  EXPECT_EQ(j["events"]["right"].get<std::uint64_t>(), info.events_right);
  EXPECT_EQ(j["scenario"].get<std::string>(), "smoke");
  EXPECT_GT(info.events_left, 0u);
  EXPECT_EQ(info.imu_samples, 251u);  // 0.25 s at 1 kHz, both ends
  EXPECT_EQ(info.poses, 31u);         // 0.25 s at 120 Hz, both ends
  std::istringstream tum(slurp(d / "gt.tum"));
  std::string line;
  std::uint64_t lines = 0;
  while (std::getline(tum, line)) {
    std::istringstream row(line);
    std::vector<double> v((std::istream_iterator<double>(row)), std::istream_iterator<double>());
    ASSERT_EQ(v.size(), 8u) << line;
    ++lines;
  }
  EXPECT_EQ(lines, info.poses);
  // The calibration reads back as the simulator's rig.
  const StereoRig rig = io::load_kalibr_dir((d / "calibration").string());
  EXPECT_NEAR(rig.baseline(), sim.rig().baseline(), 1e-9);
  EXPECT_NEAR(rig.left->fx(), sim.rig().left->fx(), 1e-9);
  EXPECT_TRUE(rig.T_b_cl.isApprox(sim.rig().T_b_cl, 1e-9));
  EXPECT_NEAR(rig.imu.acc_noise_density, sim.rig().imu.acc_noise_density, 1e-12);

  if (info.bag_written) {
    // The bag reads back through the project's own reader with the same counts.
    io::SourceOptions so;
    so.gt_topic = "/gt/pose";
    auto src = io::open_event_source((d / "data.bag").string(), so);
    std::uint64_t l = 0, r = 0, imu = 0, gt = 0;
    while (auto p = src->next()) {
      l += p->left.size();
      r += p->right.size();
      imu += p->imu.size();
      gt += p->ground_truth.size();
    }
    EXPECT_EQ(l, info.events_left);
    EXPECT_EQ(r, info.events_right);
    EXPECT_EQ(imu, info.imu_samples);
    EXPECT_EQ(gt, info.poses);
  }
}

TEST(SimDataset, SameSeedSameBytes) {
  const fs::path a = temp_dir("seed_a"), b = temp_dir("seed_b");
  Simulator sa(tiny_smoke());
  Simulator sb(tiny_smoke());
  const auto ia = write_dataset(sa, a);
  (void)write_dataset(sb, b);
  EXPECT_EQ(slurp(a / "gt.tum"), slurp(b / "gt.tum"));
  if (ia.bag_written) {
    const std::string bag_a = slurp(a / "data.bag");
    EXPECT_GT(bag_a.size(), 1000u);
    EXPECT_TRUE(bag_a == slurp(b / "data.bag"));
  }
}

TEST(SimDataset, TumLineKeepsNanoseconds) {
  PoseStamped p;
  p.t_ns = 1'700'000'000'123'456'789;
  p.p_w_b = Eigen::Vector3d(1, 2, 3);
  EXPECT_EQ(tum_line(p),
            "1700000000.123456789 1.000000000 2.000000000 3.000000000 0.000000000 0.000000000 "
            "0.000000000 1.000000000\n");
}

}  // namespace
}  // namespace aquaev::sim

namespace aquaev::sim {
namespace {

TEST(SimSource, EventSourceYieldsTheSimulatorsPackets) {
  Scenario s = load_scenario("smoke");
  s.duration_s = 0.1;
  s.scene.texture_px = 1024;
  s.scene.texel_m = 0.006;
  SimulatorSource src(s);
  Simulator ref(s);
  int n = 0;
  while (auto p = src.next()) {
    auto q = ref.next_packet();
    ASSERT_TRUE(q.has_value());
    EXPECT_TRUE(*p == *q);
    ++n;
  }
  EXPECT_EQ(n, 6);
  EXPECT_EQ(src.info().width, 346);
  EXPECT_EQ(src.stats().events_left, ref.stats().events[kLeft]);
}

}  // namespace
}  // namespace aquaev::sim
