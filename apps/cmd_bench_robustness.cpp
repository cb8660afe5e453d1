/// `aquaev bench robustness`: draws N sequences from the ranges of config/robustness.yaml (one per
/// seed, reproducible), simulates each once, runs `aquaev run` on it with the IMU and on stereo
/// events only (independent children, --jobs in parallel, resumable), and writes robustness.csv,
/// robustness.md and robustness.json (docs/benchmarks.md, "Robustness on randomised sequences").

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aquaev/core/error.hpp"
#include "aquaev/core/params.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/robustness.hpp"
#include "aquaev/sim/simulator.hpp"

#include "commands.hpp"
#include "suite/robustness.hpp"
#include "suite/runner.hpp"
#include "suite/suite.hpp"

namespace aquaev::app {

namespace {

namespace fs = std::filesystem;
using suite::Mode;

struct RobustArgs {
  int seeds = 0;
  std::int64_t seed_base = 1;
  std::string out, program, ranges, config;
  int jobs = 1;
  double duration_s = 0.0, min_coverage = 0.5;
  bool keep_data = false, realtime = false, retry_failed = false;
};

constexpr Mode kModes[] = {Mode::kImu, Mode::kEventsOnly};

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw InputError(fmt::format("cannot write '{}'", path.string()));
  out << text;
  if (!out) throw InputError(fmt::format("cannot write '{}'", path.string()));
}

/// Writes `text` to `path`, or checks that an existing file holds exactly that (a resumed bench
/// must draw the same sequences).
void write_or_check(const fs::path& path, const std::string& text, const std::string& what) {
  if (fs::exists(path)) {
    if (read_text(path) != text)
      throw InputError(fmt::format(
          "bench robustness: {} differs from the one in '{}' (other ranges, duration or drawing "
          "code); use a new --out",
          what, path.string()));
    return;
  }
  write_text(path, text);
}

template <class S>
std::string yaml_of(const S& options) {
  std::ostringstream s;
  auto copy = options;
  params::print_yaml(s, copy);
  return s.str();
}

fs::path default_ranges() {
  const fs::path dir = sim::scenario_directory();
  return dir.empty() ? fs::path("config/robustness.yaml") : dir.parent_path() / "robustness.yaml";
}

struct Paths {
  fs::path seed_dir, data, calib;
  [[nodiscard]] fs::path run(Mode m) const { return seed_dir / suite::mode_name(m); }
};

Paths paths_of(const fs::path& root, std::int64_t seed) {
  Paths p;
  p.seed_dir = root / "seeds" / std::to_string(seed);
  p.data = p.seed_dir / "data";
  p.calib = p.seed_dir / "calibration_slam";
  return p;
}

/// Draws one seed's sequence and writes scenario.yaml, parameters.json and the SLAM calibration.
sim::DrawnSequence prepare_seed(const sim::RobustnessRanges& ranges, std::int64_t seed,
                                double duration_s, const Paths& p) {
  auto drawn = sim::draw_sequence(ranges, seed, duration_s);
  fs::create_directories(p.calib);
  write_or_check(p.seed_dir / "scenario.yaml", yaml_of(drawn.scenario), "the drawn scenario");
  nlohmann::ordered_json params;
  for (const auto& [name, value] : drawn.parameters) params[name] = value;
  write_text(p.seed_dir / "parameters.json", params.dump(2) + "\n");
  const StereoRig rig = sim::make_rig(drawn.calibration);
  io::write_kalibr_camchain((p.calib / "camchain-imucam.yaml").string(), rig);
  io::write_kalibr_imu((p.calib / "imu.yaml").string(), rig.imu,
                       drawn.calibration.output.imu_topic);
  return drawn;
}

suite::Job run_job(const RobustArgs& a, const std::string& program, std::int64_t seed,
                   const Paths& p, Mode mode, std::shared_ptr<int> remaining) {
  const fs::path dir = p.run(mode);
  fs::create_directories(dir);
  suite::Job job;
  job.argv = {
      program, "run",        "--input", (p.data / "data.bag").string(), "--calib", p.calib.string(),
      "--out", dir.string(), "--gt",    (p.data / "gt.tum").string(),   "-q"};
  if (mode == Mode::kEventsOnly) job.argv.push_back("--no-imu");
  if (!a.realtime) job.argv.push_back("--serial");
  if (!a.config.empty()) {
    job.argv.push_back("--config");
    job.argv.push_back(a.config);
  }
  job.log = dir / "run.log";
  job.name = fmt::format("seed {} {}", seed, suite::mode_name(mode));
  const double min_cov = a.min_coverage;
  const bool keep = a.keep_data;
  const std::string name = job.name;
  const fs::path bag = p.data / "data.bag";
  job.on_exit = [dir, name, seed, mode, min_cov, remaining, keep, bag](int code, double wall) {
    suite::write_status(dir, {code, wall});
    const auto r = suite::read_robust_run(dir, seed, mode, min_cov, 0.0);
    std::cerr << fmt::format(
        "  {:<22} exit {:>3} {:6.1f} s  {}\n", name, code, wall,
        r.failed ? "FAILED: " + r.reason
                 : fmt::format("ATE {:.2f} % of the path, coverage {:.2f}, re-initialisations {}",
                               r.ate_pct().value_or(NAN), r.coverage.value_or(NAN),
                               r.reinitialisations));
    if (--*remaining == 0 && !keep) {
      std::error_code ec;
      fs::remove(bag, ec);  // the bulk of the data; gt.tum, info.json, calibration/ stay
    }
  };
  return job;
}

/// The jobs of one seed: its simulation when the data is missing, then the runs still to do.
std::vector<suite::Job> seed_jobs(const RobustArgs& a, const std::string& self,
                                  const std::string& program, std::int64_t seed, const Paths& p) {
  std::vector<Mode> pending;
  for (Mode m : kModes)
    if (!suite::run_done(p.run(m), a.retry_failed)) pending.push_back(m);
  if (pending.empty()) return {};
  auto runs = [a, program, seed, p, pending]() {
    auto remaining = std::make_shared<int>(static_cast<int>(pending.size()));
    std::vector<suite::Job> jobs;
    for (Mode m : pending) {
      fs::remove(p.run(m) / "status.json");
      fs::remove(p.run(m) / "summary.json");
      jobs.push_back(run_job(a, program, seed, p, m, remaining));
    }
    return jobs;
  };
  if (fs::exists(p.data / "info.json") && fs::exists(p.data / "data.bag")) return runs();
  fs::create_directories(p.data);
  fs::remove(p.data / "info.json");  // written last by simulate: its presence marks complete data
  suite::Job sim;
  sim.argv = {self,
              "simulate",
              "--scenario",
              (p.seed_dir / "scenario.yaml").string(),
              "--out",
              p.data.string(),
              "-q",
              "--threads",
              a.jobs >= 2 ? "1" : "2"};
  sim.log = p.data / "simulate.log";
  sim.name = fmt::format("simulate seed {}", seed);
  const std::string name = sim.name;
  const fs::path data = p.data;
  sim.on_exit = [name, data](int code, double wall) {
    suite::write_status(data, {code, wall});
    std::cerr << fmt::format("  {:<22} exit {:>3} {:6.1f} s\n", name, code, wall);
  };
  sim.then = [runs, data](int code) {
    if (code != 0 || !fs::exists(data / "info.json") || !fs::exists(data / "data.bag"))
      return std::vector<suite::Job>{};  // the seed shows as not run; see data/simulate.log
    return runs();
  };
  return {sim};
}

suite::SeedResult collect(const RobustArgs& a, std::int64_t seed, const Paths& p,
                          const sim::DrawnSequence& drawn) {
  suite::SeedResult s;
  s.seed = seed;
  s.parameters = drawn.parameters;
  double t0_s = 0.0;
  std::ifstream in(p.data / "info.json");
  if (in) {
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (!j.is_discarded()) {
      if (j.contains("event_rate_per_camera_hz"))
        s.event_rate_per_camera_hz = j["event_rate_per_camera_hz"].get<double>();
      if (j.contains("path_length_m")) s.path_length_m = j["path_length_m"].get<double>();
      t0_s = static_cast<double>(j.value("start_time_ns", std::int64_t{0})) * 1e-9;
    }
  }
  if (const auto st = suite::read_status(p.data)) s.simulate_wall_s = st->wall_s;
  for (Mode m : kModes)
    s.runs.push_back(suite::read_robust_run(p.run(m), seed, m, a.min_coverage, t0_s));
  return s;
}

void run_robustness(const RobustArgs& a) {
  const auto t_start = std::chrono::steady_clock::now();
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::string program = self;
  if (!a.program.empty()) {
    program = fs::absolute(a.program).string();
    if (!fs::is_regular_file(program))
      throw InputError(fmt::format("bench robustness: --program '{}' does not exist", a.program));
  }
  const fs::path ranges_path = a.ranges.empty() ? default_ranges() : fs::path(a.ranges);
  if (!fs::is_regular_file(ranges_path))
    throw InputError(fmt::format("bench robustness: no ranges file '{}' (pass --ranges FILE)",
                                 ranges_path.string()));
  sim::RobustnessRanges ranges;
  io::load_yaml_file(ranges_path.string(), ranges);
  sim::validate(ranges);
  if (a.duration_s > 0) ranges.duration_s = a.duration_s;
  const double duration = ranges.duration_s;

  const fs::path root = a.out;
  fs::create_directories(root / "seeds");
  write_or_check(root / "ranges.yaml", yaml_of(ranges), "the ranges (with the duration)");

  std::vector<sim::DrawnSequence> drawn;
  std::vector<suite::Job> jobs;
  for (std::int64_t seed = a.seed_base; seed < a.seed_base + a.seeds; ++seed) {
    const Paths p = paths_of(root, seed);
    drawn.push_back(prepare_seed(ranges, seed, duration, p));
    auto j = seed_jobs(a, self, program, seed, p);
    jobs.insert(jobs.end(), std::make_move_iterator(j.begin()), std::make_move_iterator(j.end()));
  }
  std::cerr << fmt::format(
      "bench robustness: seeds {}..{}, {} s each, {} job(s) to start, {} in parallel\n",
      a.seed_base, a.seed_base + a.seeds - 1, duration, jobs.size(), a.jobs);
  suite::run_jobs(std::move(jobs), a.jobs);

  std::vector<suite::SeedResult> results;
  for (std::int64_t k = 0; k < a.seeds; ++k) {
    const std::int64_t seed = a.seed_base + k;
    results.push_back(collect(a, seed, paths_of(root, seed), drawn[static_cast<std::size_t>(k)]));
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  nlohmann::ordered_json meta;
  meta["seed_base"] = a.seed_base;
  meta["seeds"] = a.seeds;
  meta["duration_s"] = duration;
  meta["ranges"] = ranges_path.string();
  meta["program"] = program;
  meta["config"] = a.config;
  meta["serial"] = !a.realtime;
  meta["min_coverage"] = a.min_coverage;
  meta["wall_s"] = wall;
  const auto json = suite::robustness_json(results, meta);
  write_text(root / "robustness.json", json.dump(2) + "\n");
  write_text(root / "robustness.csv", suite::robustness_csv(results));
  const std::string intro = fmt::format(
      "Seeds {}..{} drawn from `{}`, {} s each, program `{}`{}, {} runs. ATE: SE(3)-aligned "
      "translation RMSE over the estimated poses (evo's) as % of the ground-truth path length; "
      "time-weighted ATE: every second of the estimate counts alike, whatever its pose rate "
      "(docs/evaluation.md); statistics over the runs that did not fail (p90 interpolated "
      "between order statistics). A run fails when the child exits non-zero, has no ATE or "
      "covers less than {:.2f} of the ground-truth time span; re-initialisations are counted "
      "separately (Rn). First pose: data time from the start of the recording.",
      a.seed_base, a.seed_base + a.seeds - 1, ranges_path.string(), duration, program,
      a.config.empty() ? "" : fmt::format(", config `{}`", a.config),
      a.realtime ? "real-time (threaded)" : "serial", a.min_coverage);
  write_text(root / "robustness.md",
             suite::robustness_markdown(results, "Robustness on randomised sequences", intro));

  std::cout << fmt::format("{:<12} {:>5} {:>8} {:>8} {:>10} {:>8} {:>8} {:>10} {:>11} {:>9}\n",
                           "mode", "runs", "failures", "reinits", "ATE% med", "p90", "max",
                           "tw-ATE med", "first pose", "coverage");
  for (Mode m : kModes) {
    const auto& s = json[suite::mode_name(m)];
    auto num = [&s](const char* k) {
      return s[k].is_number() ? fmt::format("{:.3f}", s[k].get<double>()) : std::string("-");
    };
    std::cout << fmt::format("{:<12} {:>5} {:>8} {:>8} {:>10} {:>8} {:>8} {:>10} {:>11} {:>9}\n",
                             suite::mode_name(m), s["runs"].get<int>(), s["failures"].get<int>(),
                             s["reinitialisations"].get<int>(), num("ate_pct_median"),
                             num("ate_pct_p90"), num("ate_pct_max"), num("ate_time_pct_median"),
                             num("first_pose_s_median"), num("coverage_median"));
  }
  std::cout << fmt::format("wrote {0}/robustness.csv, robustness.md, robustness.json ({1:.0f} s)\n",
                           root.string(), wall);
}

}  // namespace

void add_bench_robustness(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "robustness",
      "Draw N sequences from the ranges of a YAML file (seeds B..B+N-1, reproducible), simulate "
      "each once and run `aquaev run` on it with the IMU and on stereo events only (independent "
      "children, resumable); write DIR/robustness.csv, robustness.md and robustness.json.");
  auto a = std::make_shared<RobustArgs>();
  cmd->add_option("--seeds", a->seeds, "Number of sequences")
      ->required()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--seed-base", a->seed_base, "First seed")->capture_default_str();
  cmd->add_option("--out,-o", a->out, "Output folder")->required();
  cmd->add_option("--jobs,-j", a->jobs, "Children (simulations and runs) in parallel")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--duration", a->duration_s,
                  "Seconds of each sequence (default: duration_s of the ranges file)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--ranges", a->ranges, "Ranges file (default: config/robustness.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--config,-c", a->config, "YAML configuration passed to every run")
      ->check(CLI::ExistingFile);
  cmd->add_option("--program", a->program,
                  "The aquaev binary that runs the sequences (default: this one; simulation always "
                  "uses this one)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--min-coverage", a->min_coverage,
                  "A run covering less than this fraction of the ground-truth time span fails")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--keep-data", a->keep_data, "Keep each sequence's data.bag after its runs");
  cmd->add_flag("--realtime", a->realtime,
                "Run the children in real-time mode (threaded tau search) instead of --serial");
  cmd->add_flag("--retry-failed", a->retry_failed, "Re-run runs whose child failed");
  cmd->callback([a] {
    if (!a->config.empty()) a->config = fs::absolute(a->config).string();
    run_robustness(*a);
  });
}

}  // namespace aquaev::app
