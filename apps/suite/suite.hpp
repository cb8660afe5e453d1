#pragma once
/// \file The `aquaev bench suite` machinery kept apart from the command so that it can be tested
/// on fake run folders: the paper's Table I configurations, run folders and their resume rule,
/// reading a finished run, and building the ablation and timing tables (docs/benchmarks.md).

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace aquaev::suite {

/// One configuration of the ablation: a YAML override of the defaults.
struct SuiteConfig {
  std::string name;      ///< e.g. "esio_50"
  std::string label;     ///< column title, e.g. "ESIO-like 50 ms"
  std::string yaml;      ///< the override written to DIR/configs/<name>.yaml
  bool in_table = true;  ///< false: a figure-only run (not a Table I column)
};

/// The paper's Table I columns (esio_20/50/80, ours_20/50/80, full) followed by the figure-only
/// "ours_50_first_only" (ours_50 with only the triangulation switched to first_only, Fig. 4).
std::vector<SuiteConfig> paper_configs();

/// Splits "a,b,c" (empty items dropped).
std::vector<std::string> split_list(const std::string& text);

/// What one child run is.
struct RunSpec {
  std::string scenario;  ///< "S05"
  std::string config;    ///< SuiteConfig::name
  bool imu = true;
  bool serial = true;  ///< false: a real-time-factor run (threaded tau search, solve budget)
};

/// DIR/runs/<scenario>/<config>_<imu|noimu>[_rt] (rt = non-serial).
std::filesystem::path run_dir(const std::filesystem::path& root, const RunSpec& spec);

/// The parent's record of a child (DIR/.../status.json), written when the child ends.
struct RunStatus {
  int exit_code = 0;    ///< exit status, or -signal when killed by a signal
  double wall_s = 0.0;  ///< wall-clock time of the child
};
void write_status(const std::filesystem::path& dir, const RunStatus& status);
std::optional<RunStatus> read_status(const std::filesystem::path& dir);

/// What both benches read from a child's folder: status.json and the parsed summary.json.
struct RunFolder {
  bool present = false;  ///< summary.json or status.json exists
  std::optional<RunStatus> status;
  std::optional<nlohmann::json> summary;
  /// Why the child counts as failed: "exit code N" / "killed by signal N", then "no summary.json"
  /// or "unreadable summary.json" (empty for a good run and for one not run).
  std::vector<std::string> problems;
};
RunFolder read_run_folder(const std::filesystem::path& dir);

/// Resume rule: a run is done when its summary.json exists, or when status.json records that the
/// child failed (a crash is not retried unless retry_failed).
bool run_done(const std::filesystem::path& dir, bool retry_failed = false);

/// A finished (or missing) run as the tables see it.
struct RunResult {
  RunSpec spec;
  bool present = false;  ///< summary.json or status.json exists
  bool failed = false;   ///< crashed, non-zero exit, re-initialised, no ATE, or low coverage
  std::string reason;    ///< why it failed (empty when not failed)
  std::optional<double> rmse_m, sd_m;
  double rtf = 0.0, duration_s = 0.0, processing_s = 0.0;
  int frames = 0, poses = 0, reinitialisations = 0;
  std::optional<double> path_length_m;
  std::optional<double> coverage;  ///< summary.json coverage: the time the poses cover
};

/// Reads dir/summary.json and dir/status.json and classifies the run. A run whose poses cover
/// less than min_coverage of the time (summary.json coverage; of its frames when the summary has
/// no coverage) also fails (its ATE covers only a fragment).
RunResult read_run(const std::filesystem::path& dir, const RunSpec& spec,
                   double min_coverage = 0.5);

/// A CSV file as columns of text (header names -> values per row).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  /// Column index, or -1.
  [[nodiscard]] int column(const std::string& name) const;
  /// The numeric values of a column (unparsable cells become NaN; empty when the column is absent).
  [[nodiscard]] std::vector<double> numbers(const std::string& name) const;
};
/// The cells of one comma-separated line (no quoting; a trailing comma ends with an empty cell).
std::vector<std::string> split_csv_line(const std::string& line);
/// Reads a comma-separated file with a header line (no quoting; throws InputError if unreadable).
Csv read_csv(const std::filesystem::path& path);

/// Ablation table (Table I shape): rows scenarios, columns configs, "RMSE / S.D." in metres, the
/// lowest RMSE of a row in bold, failures as "✗ reason". One table for the given IMU setting.
std::string ablation_markdown(const std::vector<RunResult>& results,
                              const std::vector<std::string>& scenarios,
                              const std::vector<SuiteConfig>& configs, bool imu);
/// Every table run as one CSV line (scenario,config,imu,status,reason,rmse_m,sd_m,...).
std::string ablation_csv(const std::vector<RunResult>& results);

/// Mean per-module times over the frames where a module ran (Table IV shape).
struct TimingRow {
  std::string module;  ///< "metric", "BO", ...
  double mean_ms = 0.0;
  int samples = 0;     ///< frames (or calls) averaged
  std::string source;  ///< which runs and column
};
/// Averages column `column` of every diagnostics.csv, over rows where it is > 0 (only_positive)
/// or over tracked rows (tracked == 1).
TimingRow average_column(const std::vector<std::filesystem::path>& diagnostics,
                         const std::string& module, const std::string& column, bool only_positive,
                         const std::string& source);
/// The timing table as markdown.
std::string timing_markdown(const std::vector<TimingRow>& rows);

/// Markdown table (header row + rows; cells as given) and its HTML twin.
std::string markdown_table(const std::vector<std::string>& header,
                           const std::vector<std::vector<std::string>>& rows);
/// Converts the pipe tables and headings/paragraphs of our own markdown to HTML (only the subset
/// the suite writes: "# ", "## ", "| ... |" rows, blank lines, text lines; **bold**).
std::string markdown_to_html(const std::string& markdown);
/// Escapes <, > and & for HTML text.
std::string html_escape(const std::string& text);
/// Standard base64 (RFC 4648) of bytes.
std::string base64(const std::string& bytes);

}  // namespace aquaev::suite
