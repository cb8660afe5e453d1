/// `aquaev bench robustness` helpers on fake run folders: failure times from diagnostics.csv
/// (whose failure text holds commas), the failure rule, the per-mode statistics and the CSV/JSON.

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "suite/robustness.hpp"
#include "suite/suite.hpp"

namespace fs = std::filesystem;

namespace aquaev::suite {
namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("aquaev_test_bench_robustness_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// A finished run folder: status.json, summary.json and a diagnostics.csv with one failure.
void fake_run(const fs::path& dir, int exit_code, const nlohmann::json& summary,
              bool with_failure) {
  fs::create_directories(dir);
  write_status(dir, {exit_code, 12.5});
  if (!summary.is_null()) std::ofstream(dir / "summary.json") << summary.dump();
  std::ofstream csv(dir / "diagnostics.csv");
  csv << "t_s,tracked,state,reinitialisations,failure,solve_ms,tracked_landmarks\n";
  csv << "100.016666667,1,tracking,0,,1.5,40\n";
  if (with_failure) {
    csv << "102.500000000,1,lost,1,too few tracked landmarks (3 with depth, 1 anchored in earlier "
           "frames; 0.20 s since the previous frame),2.0,1\n";
  }
  csv << "102.516666667,1,initializing,1,,0.0,0\n";
}

nlohmann::json summary(double ate, double path, double coverage, int reinit) {
  return {{"frames", 1200},         {"poses", 1100},       {"reinitialisations", reinit},
          {"realtime_factor", 0.4}, {"ate_rmse_m", ate},   {"gt_path_length_m", path},
          {"coverage", coverage},   {"first_pose_s", 0.35}};
}

TEST(BenchRobustness, FailureTimesAndTextWithCommas) {
  const fs::path d = fresh_dir("failures");
  fake_run(d, 0, summary(0.02, 4.0, 0.95, 1), true);
  const auto f = read_failures(d / "diagnostics.csv", 100.0);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_NEAR(f[0].t_s, 2.5, 1e-9);
  EXPECT_EQ(f[0].reason,
            "too few tracked landmarks (3 with depth, 1 anchored in earlier frames; 0.20 s since "
            "the previous frame)");
  EXPECT_TRUE(read_failures(d / "missing.csv", 0.0).empty());
}

TEST(BenchRobustness, ReadRunAppliesTheFailureRule) {
  const fs::path root = fresh_dir("rule");
  // Re-initialised but good ATE and coverage: not a failure, the re-initialisation is counted.
  fake_run(root / "a", 0, summary(0.02, 4.0, 0.95, 1), true);
  const RobustRun a = read_robust_run(root / "a", 5, Mode::kImu, 0.5, 100.0);
  EXPECT_TRUE(a.present);
  EXPECT_FALSE(a.failed) << a.reason;
  EXPECT_EQ(a.reinitialisations, 1);
  ASSERT_TRUE(a.ate_pct());
  EXPECT_NEAR(*a.ate_pct(), 0.5, 1e-12);
  EXPECT_EQ(a.failures.size(), 1u);
  EXPECT_DOUBLE_EQ(*a.first_pose_s, 0.35);
  EXPECT_DOUBLE_EQ(a.wall_s, 12.5);
  EXPECT_FALSE(a.ate_time_pct());  // an older summary.json without the time-weighted ATE
  auto with_time = summary(0.02, 4.0, 0.95, 0);
  with_time["ate_time_rmse_m"] = 0.03;
  fake_run(root / "a2", 0, with_time, false);
  const auto a2 = read_robust_run(root / "a2", 5, Mode::kImu, 0.5, 0.0).ate_time_pct();
  ASSERT_TRUE(a2);
  EXPECT_NEAR(*a2, 0.75, 1e-12);
  // Low coverage fails (threshold is an option).
  fake_run(root / "b", 0, summary(0.02, 4.0, 0.4, 0), false);
  EXPECT_TRUE(read_robust_run(root / "b", 5, Mode::kImu, 0.5, 0.0).failed);
  EXPECT_FALSE(read_robust_run(root / "b", 5, Mode::kImu, 0.3, 0.0).failed);
  // Non-zero exit, no summary, no ATE.
  fake_run(root / "c", 1, nlohmann::json(), false);
  const RobustRun c = read_robust_run(root / "c", 5, Mode::kEventsOnly, 0.5, 0.0);
  EXPECT_TRUE(c.failed);
  EXPECT_NE(c.reason.find("exit code 1"), std::string::npos) << c.reason;
  auto no_ate = summary(0.0, 4.0, 0.9, 0);
  no_ate.erase("ate_rmse_m");
  fake_run(root / "d", 0, no_ate, false);
  const RobustRun dr = read_robust_run(root / "d", 5, Mode::kImu, 0.5, 0.0);
  EXPECT_TRUE(dr.failed);
  EXPECT_EQ(dr.reason, "no ATE");
  // Not run at all.
  const RobustRun e = read_robust_run(root / "e", 5, Mode::kImu, 0.5, 0.0);
  EXPECT_FALSE(e.present);
  EXPECT_TRUE(e.failed);
}

TEST(BenchRobustness, PercentileInterpolatesBetweenOrderStatistics) {
  EXPECT_DOUBLE_EQ(percentile({3.0, 1.0, 2.0}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(percentile({1.0, 2.0, 3.0, 4.0}, 0.5), 2.5);
  EXPECT_NEAR(percentile({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 0.9), 9.1, 1e-12);
  EXPECT_DOUBLE_EQ(percentile({1.0, 2.0}, 1.0), 2.0);
  EXPECT_TRUE(std::isnan(percentile({}, 0.5)));
}

TEST(BenchRobustness, ModeStatsCountFailuresAndReinitsSeparately) {
  std::vector<RobustRun> runs;
  auto run = [](Mode m, double ate_pct, bool failed, int reinit) {
    RobustRun r;
    r.mode = m;
    r.present = true;
    r.failed = failed;
    r.ate_rmse_m = ate_pct / 100.0;
    r.ate_time_rmse_m = 2.0 * ate_pct / 100.0;
    r.path_length_m = 1.0;
    r.reinitialisations = reinit;
    r.coverage = failed ? 0.2 : 0.9;
    r.first_pose_s = ate_pct;
    return r;
  };
  runs.push_back(run(Mode::kImu, 0.2, false, 0));
  runs.push_back(run(Mode::kImu, 0.4, false, 2));
  runs.push_back(run(Mode::kImu, 0.6, false, 0));
  runs.push_back(run(Mode::kImu, 9.0, true, 1));  // failed: not in the ATE statistics
  runs.push_back(run(Mode::kEventsOnly, 1.0, false, 0));
  const ModeStats s = mode_stats(runs, Mode::kImu);
  EXPECT_EQ(s.runs, 4);
  EXPECT_EQ(s.failures, 1);
  EXPECT_EQ(s.reinitialisations, 3);
  EXPECT_EQ(s.runs_with_reinit, 2);
  EXPECT_EQ(s.ate_runs, 3);
  EXPECT_NEAR(s.ate_pct_median, 0.4, 1e-12);
  EXPECT_NEAR(s.ate_pct_p90, 0.56, 1e-12);
  EXPECT_NEAR(s.ate_pct_max, 0.6, 1e-12);
  EXPECT_NEAR(s.ate_time_pct_median, 0.8, 1e-12);
  EXPECT_NEAR(s.ate_time_pct_p90, 1.12, 1e-12);
  EXPECT_NEAR(s.ate_time_pct_max, 1.2, 1e-12);
  EXPECT_NEAR(s.coverage_median, 0.9, 1e-12);
  EXPECT_EQ(mode_stats(runs, Mode::kEventsOnly).runs, 1);
  const auto j = s.to_json();
  for (const char* k :
       {"runs", "failures", "reinitialisations", "runs_with_reinit", "ate_pct_median",
        "ate_pct_p90", "ate_pct_max", "ate_time_pct_median", "ate_time_pct_p90", "ate_time_pct_max",
        "first_pose_s_median", "coverage_median"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_TRUE(mode_stats({}, Mode::kImu).to_json()["ate_pct_median"].is_null());
}

TEST(BenchRobustness, CsvAndJsonHoldEverySeedAndMode) {
  const fs::path root = fresh_dir("outputs");
  fake_run(root / "imu", 0, summary(0.02, 4.0, 0.95, 1), true);
  fake_run(root / "ev", 0, summary(0.08, 4.0, 0.9, 0), false);
  SeedResult s;
  s.seed = 1000;
  s.parameters = {{"camera.left.fx", 301.5}, {"motion.shape", 2}, {"motion.stops", 1}};
  s.event_rate_per_camera_hz = 140000;
  s.simulate_wall_s = 50.0;
  s.runs = {read_robust_run(root / "imu", 1000, Mode::kImu, 0.5, 100.0),
            read_robust_run(root / "ev", 1000, Mode::kEventsOnly, 0.5, 100.0)};
  const std::string csv_text = robustness_csv({s});
  std::ofstream(root / "r.csv") << csv_text;
  const Csv csv = read_csv(root / "r.csv");
  ASSERT_EQ(csv.rows.size(), 2u);
  EXPECT_EQ(csv.header[0], "seed");
  EXPECT_EQ(csv.header[1], "camera.left.fx");
  EXPECT_EQ(csv.header[4], "mode");
  for (const auto& row : csv.rows) EXPECT_EQ(row.size(), csv.header.size());  // no stray commas
  EXPECT_EQ(csv.rows[0][csv.column("mode")], "imu");
  EXPECT_NEAR(csv.numbers("ate_pct")[1], 2.0, 1e-9);
  EXPECT_NE(csv.rows[0][csv.column("backend_failures")].find("2.50 s: too few tracked"),
            std::string::npos);
  const auto j = robustness_json({s}, {{"seed_base", 1000}});
  EXPECT_EQ(j["seed_base"], 1000);
  EXPECT_EQ(j["imu"]["runs"], 1);
  EXPECT_EQ(j["imu"]["reinitialisations"], 1);
  EXPECT_EQ(j["events_only"]["failures"], 0);
  EXPECT_NEAR(j["events_only"]["ate_pct_median"].get<double>(), 2.0, 1e-9);
  EXPECT_DOUBLE_EQ(j["timing"]["simulate_wall_s_median"].get<double>(), 50.0);
  const std::string md = robustness_markdown({s}, "T", "intro");
  EXPECT_NE(md.find("| 1000 | cross |"), std::string::npos) << md;
  EXPECT_NE(md.find("0.50 %, cov 0.95, R1"), std::string::npos) << md;
}

}  // namespace
}  // namespace aquaev::suite
