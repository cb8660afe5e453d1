#pragma once
/// \file Scenario files and the simulated dataset on disk: DIR/data.bag (events, IMU, ground
/// truth), DIR/gt.tum, DIR/calibration/ (Kalibr), DIR/info.json, DIR/scenario.yaml and optional
/// previews. This part links io (YAML, bag, Kalibr) and OpenCV (PNG); the simulator itself does
/// not.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "aquaev/sim/scenario.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev::sim {

/// Where named scenarios live: $AQUAEV_SCENARIO_DIR, else <source>/config/scenarios, else
/// <exe>/../share/aquaev/scenarios. Empty when none exists.
std::filesystem::path scenario_directory();
/// Names of the scenarios found there ("smoke", "uwe-sim/S01", ...), sorted.
std::vector<std::string> list_scenarios();
/// Loads a scenario from a .yaml path or a name under scenario_directory(). An unknown name is an
/// InputError listing the available ones; bad keys are ConfigError naming the key.
Scenario load_scenario(const std::string& name_or_file);

/// What the writer produced (also written as info.json).
struct DatasetInfo {
  std::string scenario, difficulty;
  std::int64_t seed = 0;
  double duration_s = 0;
  double path_length_m = 0, mean_speed_mps = 0, max_speed_mps = 0, max_angular_rate_dps = 0;
  std::uint64_t events_left = 0, events_right = 0, imu_samples = 0, poses = 0, packets = 0;
  std::uint64_t renders = 0;
  bool bag_written = false;
  double wall_time_s = 0;
};

/// Options of write_dataset.
struct WriteOptions {
  bool write_bag = true;                ///< false: everything but data.bag
  std::vector<double> preview_times_s;  ///< write preview PNGs at these times (seconds from start)
  double preview_tau_ms = 30.0;         ///< time-surface decay of the previews
  double preview_window_ms = 20.0;      ///< event-accumulation window of the previews
  /// Called after each packet with (packets done, packets total).
  std::function<void(std::int64_t, std::int64_t)> progress;
};

/// Runs the simulator to the end and writes the dataset into out_dir (created if needed).
DatasetInfo write_dataset(Simulator& sim, const std::filesystem::path& out_dir,
                          const WriteOptions& options = {});

/// Writes a TUM line "t tx ty tz qx qy qz qw" (stamp %.9f from integer nanoseconds).
std::string tum_line(const PoseStamped& p);

}  // namespace aquaev::sim
