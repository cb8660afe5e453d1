/// Issue #16: `aquaev run --serial` twice on the same input (two processes) gives byte-identical
/// trajectory.tum and diagnostics.csv once the timing columns (*_ms) are taken out, with and
/// without the IMU. The input is the smoke scenario (coarser renders), simulated into a bag (2 s).

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "suite/suite.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// diagnostics.csv without the columns whose name ends in "_ms" (wall-clock timings).
std::string without_timings(const fs::path& diagnostics) {
  std::ifstream in(diagnostics);
  std::string line, out;
  std::vector<bool> keep;
  while (std::getline(in, line)) {
    const auto cells = aquaev::suite::split_csv_line(line);
    if (keep.empty()) {
      for (const auto& c : cells) keep.push_back(!(c.size() > 3 && c.ends_with("_ms")));
    }
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (i < keep.size() && keep[i]) out += cells[i] + ',';
    }
    out += '\n';
  }
  return out;
}

int run(const std::string& cmd, const fs::path& log) {
  return std::system((cmd + " > " + log.string() + " 2>&1").c_str());
}

class SerialRuns : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest runs the two cases as parallel processes.
    root_ = fs::temp_directory_path() / ("aquaev_e2e_determinism_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    // The smoke scenario rendered at 2 px steps instead of 0.5 (a third of the simulation cost;
    // the test is about reproducibility, not accuracy).
    {
      std::ofstream yaml(root_ / "smoke_coarse.yaml");
      yaml << slurp(fs::path(AQUAEV_SOURCE_DIR) / "config/scenarios/smoke.yaml")
           << "\nevents:\n  max_pixel_motion_px: 2.0\n  max_render_interval_ms: 8.0\n";
    }
    const std::string sim = std::string(AQUAEV_EXE) + " simulate --scenario " +
                            (root_ / "smoke_coarse.yaml").string() + " --duration 2 --out " +
                            (root_ / "data").string();
    ASSERT_EQ(run(sim, root_ / "simulate.log"), 0) << slurp(root_ / "simulate.log");
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static void check_twice(const std::string& name, const std::string& flags) {
    std::vector<fs::path> dirs;
    for (int k = 0; k < 2; ++k) {
      const fs::path out = root_ / (name + std::to_string(k));
      const std::string cmd = std::string(AQUAEV_EXE) + " run --serial --quiet --input " +
                              (root_ / "data" / "data.bag").string() + " --calib " +
                              (root_ / "data" / "calibration").string() + " --out " + out.string() +
                              " " + flags;
      ASSERT_EQ(run(cmd, out.string() + ".log"), 0) << slurp(out.string() + ".log");
      dirs.push_back(out);
    }
    const std::string traj = slurp(dirs[0] / "trajectory.tum");
    EXPECT_FALSE(traj.empty());
    EXPECT_EQ(traj, slurp(dirs[1] / "trajectory.tum")) << "trajectory.tum differs";
    const std::string diag = without_timings(dirs[0] / "diagnostics.csv");
    EXPECT_GT(std::count(diag.begin(), diag.end(), '\n'), 60);
    EXPECT_EQ(diag, without_timings(dirs[1] / "diagnostics.csv")) << "diagnostics.csv differs";
    EXPECT_EQ(slurp(dirs[0] / "map.ply"), slurp(dirs[1] / "map.ply")) << "map.ply differs";
  }

  static fs::path root_;
};
fs::path SerialRuns::root_;

TEST_F(SerialRuns, WithImuByteIdentical) { check_twice("imu", ""); }

TEST_F(SerialRuns, EventsOnlyByteIdentical) { check_twice("events_only", "--no-imu"); }

}  // namespace
