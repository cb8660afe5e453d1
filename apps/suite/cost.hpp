#pragma once
/// \file `aquaev bench cost` figures kept apart from the command so that they can be tested on
/// fake run folders: per-module time from a run's diagnostics.csv, and the report as text and
/// JSON (docs/performance.md).

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "suite/runner.hpp"
#include "suite/suite.hpp"

namespace aquaev::suite {

/// One stage's time over a run: the sum of a diagnostics.csv column, per second of data.
struct ModuleCost {
  std::string name;          ///< JSON key, e.g. "frontend"
  std::string what;          ///< for people, with the column(s) it comes from
  double ms_per_data_s = 0;  ///< [ms of the stage per s of data]; NaN when the column is absent
};

/// Per-module time of one run from its diagnostics.csv (Odometry::process stages, wall time on
/// the main thread): denoising and surface update, image speed, tau controller (with BO and an
/// inline online round), rendering, M(tau), front end, back end, the rest of process(), and the
/// whole of process(). `data_s` is the run's data duration.
std::vector<ModuleCost> module_costs(const Csv& diagnostics, double data_s);

/// One child `aquaev run` of the bench.
struct CostRun {
  std::string name;  ///< "one_core" / "two_cores"
  int exit_code = 0;
  double wall_s = 0.0;
  ChildUsage usage;
  double data_s = 0.0;        ///< summary.json duration_s
  double processing_s = 0.0;  ///< summary.json processing_s (wall time in process())
  int frames = 0, reinitialisations = 0;
};

/// Everything `aquaev bench cost` reports.
struct CostReport {
  std::string input, program;
  bool imu = true;
  /// The runs used `aquaev run --serial` (tau search inline: the same work in every run; the
  /// threaded tau worker's rounds depend on scheduling, so threaded CPU figures vary by about
  /// 20 % between identical runs).
  bool serial = false;
  double data_s = 0.0;  ///< data duration of the runs (summary.json duration_s)
  /// Reading the input once, in the bench's own process, without the pipeline: CPU and wall [s].
  double read_cpu_s = 0.0, read_wall_s = 0.0;
  CostRun one_core, two_cores;
  std::vector<ModuleCost> modules;  ///< from the two-core run

  /// CPU s (all threads of the one-core child, user + system, input reading included) per s of
  /// data.
  [[nodiscard]] double cpu_s_per_data_s() const;
  /// Same without the input reading (read_cpu_s subtracted).
  [[nodiscard]] double pipeline_cpu_s_per_data_s() const;
  /// Wall time of the two-core child (start-up, reading and writing included) per s of data.
  [[nodiscard]] double rtf_wall() const;
  /// {"cpu_s_per_data_s", "rtf_wall", "peak_rss_mb", "modules": {...}, ...}.
  [[nodiscard]] nlohmann::ordered_json to_json() const;
  [[nodiscard]] std::string text() const;
};

}  // namespace aquaev::suite
