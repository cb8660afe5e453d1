/// `aquaev bench suite` end to end on the smoke scenario (simulated into the output folder, 2 s,
/// two configurations, IMU on): every output exists, the tables hold numbers, and a second
/// invocation resumes without re-running anything.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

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

TEST(E2eBenchSuite, SmokeSuiteWritesTablesFiguresAndResumes) {
  const fs::path out = fs::temp_directory_path() / "aquaev_e2e_bench_suite";
  fs::remove_all(out);
  const std::string cmd = std::string(AQUAEV_EXE) + " bench suite --suite smoke --out " +
                          out.string() +
                          " --duration 2 --configs ours_50,full --imu on --jobs 2 > " +
                          (out.string() + ".log") + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(out.string() + ".log");

  for (const char* f : {"table_ablation.md", "table_ablation.csv", "table_timing.md",
                        "table_rtf.md", "report.html", "configs/full.yaml", "data/smoke/data.bag",
                        "figures/fig6_tau_speed.png", "figures/fig2_tau_curves.png",
                        "figures/fig7_matches.png", "figures/fig4_triangulated.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  // Two serial table runs and one real-time run, each with frames and a real-time factor.
  const auto csv = aquaev::suite::read_csv(out / "table_ablation.csv");
  ASSERT_EQ(csv.rows.size(), 3u);
  for (double frames : csv.numbers("frames")) EXPECT_GT(frames, 0.0);
  for (double rtf : csv.numbers("realtime_factor")) EXPECT_GT(rtf, 0.0);
  const std::string ablation = slurp(out / "table_ablation.md");
  EXPECT_NE(ablation.find("| smoke |"), std::string::npos) << ablation;
  const std::string timing = slurp(out / "table_timing.md");
  EXPECT_EQ(timing.find("| whole frame | – |"), std::string::npos) << timing;
  EXPECT_NE(timing.find("| whole frame | "), std::string::npos) << timing;
  EXPECT_NE(slurp(out / "report.html").find("data:image/png;base64,"), std::string::npos);

  // Resume: nothing is re-run (the summaries keep their modification times).
  const auto stamp = fs::last_write_time(out / "runs/smoke/full_imu/summary.json");
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(fs::last_write_time(out / "runs/smoke/full_imu/summary.json"), stamp);
  EXPECT_NE(slurp(out.string() + ".log").find("(0 to do)"), std::string::npos);
  fs::remove_all(out);
}
