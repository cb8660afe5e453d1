#pragma once
/// \file The `aquaev bench robustness` machinery kept apart from the command so that it can be
/// tested on fake run folders: reading one finished run (summary.json, status.json and the
/// failures of diagnostics.csv), the per-mode statistics and the robustness.csv / .md / .json
/// outputs (docs/benchmarks.md, "Robustness on randomised sequences").

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace aquaev::suite {

/// The two ways every sequence is run.
enum class Mode { kImu, kEventsOnly };
/// "imu" / "events_only" (folder names and JSON keys).
std::string mode_name(Mode mode);

/// A backend failure (diagnostics.csv `failure` column) at a data time.
struct FailureEvent {
  double t_s = 0.0;  ///< seconds after the start of the recording
  std::string reason;
};
/// The non-empty `failure` cells of a diagnostics.csv with their times (t_s minus t0_s). The
/// column's text may contain commas (it is written unquoted): the cells between the columns before
/// and after it are joined back. A missing file gives no failures.
std::vector<FailureEvent> read_failures(const std::filesystem::path& diagnostics, double t0_s);

/// One finished (or missing) run of one seed in one mode.
struct RobustRun {
  std::int64_t seed = 0;
  Mode mode = Mode::kImu;
  bool present = false;  ///< status.json or summary.json exists
  bool failed = false;   ///< child failed, no ATE, or coverage below the minimum
  std::string reason;    ///< why it failed (empty when it did not)
  int exit_code = 0;
  double wall_s = 0.0;
  int frames = 0, poses = 0, reinitialisations = 0;
  double realtime_factor = 0.0;
  std::optional<double> ate_rmse_m, path_length_m, coverage, first_pose_s;
  std::optional<double> ate_time_rmse_m;  ///< summary.json ate_time_rmse_m (weighted by time)
  std::vector<FailureEvent> failures;     ///< the back end's failures (re-initialisations)
  /// ATE RMSE as a percentage of the ground-truth path length.
  [[nodiscard]] std::optional<double> ate_pct() const;
  /// The time-weighted ATE RMSE as a percentage of the path length.
  [[nodiscard]] std::optional<double> ate_time_pct() const;
};

/// Reads dir/status.json, dir/summary.json and dir/diagnostics.csv. A run fails when the child
/// exited non-zero, wrote no summary, has no ATE, or its coverage is below min_coverage;
/// re-initialisations do not make it fail (they are counted on their own). t0_s: the recording's
/// start [s] for the failure times.
RobustRun read_robust_run(const std::filesystem::path& dir, std::int64_t seed, Mode mode,
                          double min_coverage, double t0_s);

/// Percentile q in [0, 1] with linear interpolation between order statistics (numpy's default);
/// NaN for an empty sample.
double percentile(std::vector<double> values, double q);

/// The JSON figures of one mode.
struct ModeStats {
  int runs = 0;               ///< runs present
  int failures = 0;           ///< failed runs
  int reinitialisations = 0;  ///< summed over the runs
  int runs_with_reinit = 0;
  int ate_runs = 0;  ///< runs in the ATE statistics: those that did not fail
  double ate_pct_median = 0.0, ate_pct_p90 = 0.0, ate_pct_max = 0.0;  ///< NaN without ate_runs
  /// The same of the time-weighted ATE (over the runs in ate_runs that have it; NaN without).
  double ate_time_pct_median = 0.0, ate_time_pct_p90 = 0.0, ate_time_pct_max = 0.0;
  double first_pose_s_median = 0.0;  ///< over runs with a pose (NaN without)
  double coverage_median = 0.0;      ///< over runs with a coverage (NaN without)
  [[nodiscard]] nlohmann::ordered_json to_json() const;
};
ModeStats mode_stats(const std::vector<RobustRun>& runs, Mode mode);

/// Everything known about one seed.
struct SeedResult {
  std::int64_t seed = 0;
  std::vector<std::pair<std::string, double>> parameters;  ///< drawn values, fixed order
  std::optional<double> event_rate_per_camera_hz, path_length_m, simulate_wall_s;
  std::vector<RobustRun> runs;  ///< one per mode
};

/// robustness.csv: one row per seed and mode: seed, the drawn parameters, mode, status, ATE % of
/// the path, ATE RMSE, path length, coverage, re-initialisations, first pose, failure reason, the
/// back end's failures with times, exit code, wall and real-time factor, events per camera.
std::string robustness_csv(const std::vector<SeedResult>& seeds);
/// robustness.json: {"imu": ModeStats, "events_only": ModeStats} plus `meta` merged at the top.
nlohmann::ordered_json robustness_json(const std::vector<SeedResult>& seeds,
                                       const nlohmann::ordered_json& meta);
/// robustness.md: the per-mode table and one row per seed.
std::string robustness_markdown(const std::vector<SeedResult>& seeds, const std::string& title,
                                const std::string& intro);

}  // namespace aquaev::suite
