/// `aquaev bench robustness` end to end on one drawn seed of 2 s (label e2e): the seed is drawn,
/// simulated and run in both modes, the outputs hold both runs, the bag is deleted afterwards, and
/// a second invocation resumes without re-running anything.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "suite/suite.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(E2eBenchRobustness, OneSeedTwoSecondsBothModesAndResume) {
  const fs::path out = fs::temp_directory_path() / "aquaev_e2e_bench_robustness";
  fs::remove_all(out);
  const std::string cmd = std::string(AQUAEV_EXE) + " bench robustness --seeds 1 --seed-base 7 " +
                          "--duration 2 --jobs 2 --out " + out.string() + " > " +
                          (out.string() + ".log") + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(out.string() + ".log");

  for (const char* f :
       {"robustness.csv", "robustness.md", "robustness.json", "ranges.yaml",
        "seeds/7/scenario.yaml", "seeds/7/parameters.json",
        "seeds/7/calibration_slam/camchain-imucam.yaml", "seeds/7/data/gt.tum",
        "seeds/7/data/info.json", "seeds/7/imu/summary.json", "seeds/7/events_only/summary.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  EXPECT_FALSE(fs::exists(out / "seeds/7/data/data.bag"));  // deleted after both runs
  const auto csv = aquaev::suite::read_csv(out / "robustness.csv");
  ASSERT_EQ(csv.rows.size(), 2u);
  EXPECT_EQ(csv.rows[0][csv.column("mode")], "imu");
  EXPECT_EQ(csv.rows[1][csv.column("mode")], "events_only");
  for (const auto& row : csv.rows) EXPECT_EQ(row[csv.column("seed")], "7");
  for (double frames : csv.numbers("frames")) EXPECT_GT(frames, 100.0);  // 2 s at 60 Hz
  for (double c : csv.numbers("coverage")) EXPECT_TRUE(c >= 0.0 && c <= 1.0) << c;
  std::ifstream in(out / "robustness.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["imu"]["runs"], 1);
  EXPECT_EQ(j["events_only"]["runs"], 1);
  EXPECT_EQ(j["seed_base"], 7);
  EXPECT_EQ(j["duration_s"], 2.0);
  // summary.json of `aquaev run` has the coverage and, with a pose, the time to the first pose.
  for (const char* mode : {"imu", "events_only"}) {
    const auto sum = nlohmann::json::parse(slurp(out / "seeds/7" / mode / "summary.json"));
    ASSERT_TRUE(sum.contains("coverage")) << mode;
    EXPECT_GE(sum["coverage"].get<double>(), 0.0);
    EXPECT_LE(sum["coverage"].get<double>(), 1.0);
    if (sum["poses"].get<int>() > 0) {
      ASSERT_TRUE(sum.contains("first_pose_s")) << mode;
      EXPECT_GT(sum["first_pose_s"].get<double>(), 0.0);
      EXPECT_LT(sum["first_pose_s"].get<double>(), 2.01);
    } else {
      EXPECT_FALSE(sum.contains("first_pose_s"));
    }
  }
  const auto info = nlohmann::json::parse(slurp(out / "seeds/7/data/info.json"));
  EXPECT_NEAR(info["duration_s"].get<double>(), 2.0, 1e-9);

  // Resume: nothing is re-run (the summaries keep their modification times).
  const auto stamp = fs::last_write_time(out / "seeds/7/imu/summary.json");
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(out.string() + ".log");
  EXPECT_EQ(fs::last_write_time(out / "seeds/7/imu/summary.json"), stamp);
  EXPECT_NE(slurp(out.string() + ".log").find("0 job(s) to start"), std::string::npos);
  // Other ranges in the same folder are refused (the drawn sequences would differ).
  const std::string other = std::string(AQUAEV_EXE) + " bench robustness --seeds 1 --seed-base 7 " +
                            "--duration 3 --out " + out.string() + " > /dev/null 2>&1";
  EXPECT_NE(std::system(other.c_str()), 0);
  fs::remove_all(out);
  fs::remove(out.string() + ".log");
}
