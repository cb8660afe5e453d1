/// `aquaev bench suite`: the paper's evidence on a simulated suite — every scenario in the Table I
/// configurations with and without IMU (independent `aquaev run` children, --jobs in parallel,
/// resumable), then the ablation and timing tables, the figures and one offline report.html
/// (docs/benchmarks.md).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aquaev/core/error.hpp"
#include "aquaev/eval/metrics.hpp"
#include "aquaev/eval/plot.hpp"
#include "aquaev/eval/trajectory.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/viz/plot.hpp"

#include "commands.hpp"
#include "suite/runner.hpp"
#include "suite/suite.hpp"

namespace aquaev::app {

namespace {

namespace fs = std::filesystem;
using suite::RunResult;
using suite::RunSpec;
using suite::SuiteConfig;

struct SuiteArgs {
  std::string suite = "uwe-sim", out, data, scenarios, configs, imu = "both";
  int jobs = 1, rtf_jobs = 1;
  double duration_s = 0.0, min_coverage = 0.5;
  bool no_rtf = false, no_figures = false, retry_failed = false;
};

/// A scenario of the suite: short name (folder) and the simulator's name.
struct Scenario {
  std::string name, sim_name;
  fs::path data;  ///< folder with data.bag, gt.tum, calibration/, info.json
};

std::vector<Scenario> resolve_scenarios(const SuiteArgs& a, const fs::path& data_root) {
  std::vector<Scenario> out;
  const auto wanted = suite::split_list(a.scenarios);
  for (const auto& n : sim::list_scenarios()) {
    std::string short_name;
    if (n.rfind(a.suite + "/", 0) == 0) short_name = n.substr(a.suite.size() + 1);
    if (n == a.suite) short_name = n;
    if (short_name.empty()) continue;
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), short_name) == wanted.end())
      continue;
    out.push_back({short_name, n, data_root / short_name});
  }
  for (const auto& w : wanted) {
    if (std::none_of(out.begin(), out.end(), [&](const Scenario& s) { return s.name == w; }))
      throw InputError(fmt::format("bench suite: no scenario '{}' in suite '{}'", w, a.suite));
  }
  if (out.empty()) throw InputError(fmt::format("bench suite: no scenarios in '{}'", a.suite));
  return out;
}

std::vector<SuiteConfig> select_configs(const std::string& filter) {
  auto all = suite::paper_configs();
  const auto wanted = suite::split_list(filter);
  if (wanted.empty()) return all;
  std::vector<SuiteConfig> out;
  for (const auto& w : wanted) {
    const auto it =
        std::find_if(all.begin(), all.end(), [&](const SuiteConfig& c) { return c.name == w; });
    if (it == all.end()) {
      std::string names;
      for (const auto& c : all) names += " " + c.name;
      throw InputError(fmt::format("bench suite: unknown config '{}' (known:{})", w, names));
    }
    out.push_back(*it);
  }
  return out;
}

double difficulty_score(const fs::path& info_json) {
  std::ifstream in(info_json);
  if (!in) return 0.0;
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) return 0.0;
  const std::string d = j.value("difficulty", "");
  double score = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d[i] == 'M') score += 1;
    if (d[i] == 'H') score += (i + 1 < d.size() && d[i + 1] == '+') ? 3 : 2;
  }
  return score * 10.0 + j.value("max_speed_mps", 0.0);
}

std::string write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw InputError(fmt::format("cannot write '{}'", path.string()));
  out << text;
  return path.string();
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---- stage 1: data ------------------------------------------------------------------------------

void simulate_missing(const SuiteArgs& a, const std::string& self, std::vector<Scenario>& list) {
  std::vector<suite::Job> jobs;
  for (auto& s : list) {
    if (fs::exists(s.data / "info.json") && fs::exists(s.data / "data.bag")) continue;
    fs::create_directories(s.data);
    suite::Job job;
    job.argv = {self, "simulate",  "--scenario", s.sim_name, "--out", s.data.string(),
                "-q", "--threads", "1"};
    if (a.duration_s > 0) {
      job.argv.push_back("--duration");
      job.argv.push_back(fmt::format("{}", a.duration_s));
    }
    job.log = s.data / "simulate.log";
    job.name = "simulate " + s.sim_name;
    const std::string name = job.name;
    job.on_exit = [name](int code, double wall) {
      std::cerr << fmt::format("  {} : exit {} ({:.0f} s)\n", name, code, wall);
    };
    jobs.push_back(job);
  }
  if (jobs.empty()) return;
  std::cerr << fmt::format("bench suite: simulating {} scenario(s)\n", jobs.size());
  suite::run_jobs(jobs, a.jobs);
  for (const auto& s : list) {
    if (!fs::exists(s.data / "data.bag"))
      throw InputError(fmt::format("bench suite: simulating {} failed (see {}/simulate.log)",
                                   s.sim_name, s.data.string()));
  }
}

// ---- stage 2: runs ------------------------------------------------------------------------------

suite::Job make_run_job(const std::string& self, const fs::path& root, const Scenario& s,
                        const RunSpec& spec, double duration_s) {
  const fs::path dir = suite::run_dir(root, spec);
  fs::create_directories(dir);
  suite::Job job;
  job.argv = {self,       "run",
              "--input",  (s.data / "data.bag").string(),
              "--calib",  (s.data / "calibration").string(),
              "--config", (root / "configs" / (spec.config + ".yaml")).string(),
              "--out",    dir.string(),
              "--gt",     (s.data / "gt.tum").string(),
              "-q"};
  if (!spec.imu) job.argv.push_back("--no-imu");
  if (spec.serial) job.argv.push_back("--serial");
  if (duration_s > 0) {
    job.argv.push_back("--duration");
    job.argv.push_back(fmt::format("{}", duration_s));
  }
  job.log = dir / "run.log";
  job.name = fmt::format("{} {}{}{}", s.name, spec.config, spec.imu ? "" : " no-imu",
                         spec.serial ? "" : " (real-time)");
  const std::string name = job.name;
  job.on_exit = [dir, name, spec](int code, double wall) {
    suite::write_status(dir, {code, wall});
    const auto r = suite::read_run(dir, spec);
    std::cerr << fmt::format("  {:<36} exit {:>3}  {:6.1f} s  {}\n", name, code, wall,
                             r.failed ? "FAILED: " + r.reason
                                      : fmt::format("rmse {:.3f} m, rtf {:.2f}", *r.rmse_m, r.rtf));
  };
  return job;
}

// ---- stage 4: figures ---------------------------------------------------------------------------

std::vector<double> rel_times(const std::vector<double>& t) {
  std::vector<double> out(t.size());
  const double t0 = t.empty() ? 0.0 : t.front();
  for (std::size_t i = 0; i < t.size(); ++i) out[i] = t[i] - t0;
  return out;
}

/// Fig. 6 right: tau of the full system and the ground-truth speed against time.
std::string figure_tau_speed(const fs::path& fig_dir, const fs::path& diag, const Scenario& s) {
  if (!fs::exists(diag)) return {};
  const auto csv = suite::read_csv(diag);
  const auto t = csv.numbers("t_s");
  if (t.empty()) return {};
  const double t0 = t.front();
  viz::Panel tau;
  tau.title = fmt::format("{}: tau of the full system (serial run)", s.name);
  tau.xlabel = "t [s]";
  tau.ylabel = "tau [ms]";
  viz::Series ts;
  ts.label = "tau";
  ts.x = rel_times(t);
  ts.y = csv.numbers("tau_ms");
  tau.series.push_back(ts);
  viz::Panel speed;
  speed.title = "ground-truth speed";
  speed.xlabel = "t [s]";
  speed.ylabel = "speed [m/s]";
  const auto gt = eval::read_trajectory((s.data / "gt.tum").string());
  viz::Series sp;
  sp.label = "|v| (central difference, +-2 poses)";
  for (std::size_t i = 2; i + 2 < gt.size(); ++i) {
    const double tt = static_cast<double>(gt[i].t_ns) * 1e-9 - t0;
    if (tt < 0 || tt > ts.x.back()) continue;
    const double dt = static_cast<double>(gt[i + 2].t_ns - gt[i - 2].t_ns) * 1e-9;
    if (dt <= 0) continue;
    sp.x.push_back(tt);
    sp.y.push_back((gt[i + 2].p_w_b - gt[i - 2].p_w_b).norm() / dt);
  }
  speed.series.push_back(sp);
  const fs::path out = fig_dir / "fig6_tau_speed.png";
  viz::save_png(out.string(), {tau, speed}, 1, 900, 320);
  return out.string();
}

/// Fig. 4: triangulated features over time, latest_first (ours_50) vs first_only (the same
/// configuration with only the triangulation switched) and the ESIO-like baseline.
std::string figure_triangulated(const fs::path& fig_dir, const fs::path& root, const Scenario& s) {
  viz::Panel p;
  p.title = fmt::format("{} (IMU): triangulated features per frame", s.name);
  p.xlabel = "t [s]";
  p.ylabel = "features with depth";
  const std::vector<std::pair<std::string, std::string>> runs = {
      {"ours_50", "latest_first (ours_50)"},
      {"ours_50_first_only", "first_only (ours_50, only triangulation switched)"},
      {"esio_50", "ESIO-like 50 ms (first_only, no prior)"}};
  for (const auto& [config, label] : runs) {
    const fs::path diag = suite::run_dir(root, {s.name, config, true, true}) / "diagnostics.csv";
    if (!fs::exists(diag)) continue;
    const auto csv = suite::read_csv(diag);
    viz::Series ser;
    ser.label = label;
    ser.x = rel_times(csv.numbers("t_s"));
    ser.y = csv.numbers("triangulated");
    ser.thickness = 1;
    p.series.push_back(ser);
  }
  if (p.series.empty()) return {};
  const fs::path out = fig_dir / "fig4_triangulated.png";
  viz::save_png(out.string(), {p}, 1, 900, 400);
  return out.string();
}

/// Trajectory top views of the full system against ground truth, one panel per scenario.
std::string figure_trajectories(const fs::path& fig_dir, const fs::path& root,
                                const std::vector<Scenario>& list, bool imu) {
  std::vector<viz::Panel> panels;
  for (const auto& s : list) {
    const fs::path est = suite::run_dir(root, {s.name, "full", imu, true}) / "trajectory.tum";
    if (!fs::exists(est)) continue;
    try {
      const auto gt = eval::read_trajectory((s.data / "gt.tum").string());
      const auto e = eval::read_trajectory(est.string());
      const auto pair = eval::associate_and_align(gt, e, eval::EvalOptions{});
      const auto ate = eval::compute_ate(pair);
      auto p = eval::evaluation_panels(pair, ate).front();
      p.title = fmt::format("{} {}: ATE {:.3f} m", s.name, imu ? "IMU" : "no IMU", ate.stats.rmse);
      panels.push_back(p);
    } catch (const InputError&) {
      // fewer than 3 poses: no panel
    }
  }
  if (panels.empty()) return {};
  const fs::path out = fig_dir / fmt::format("trajectories_{}.png", imu ? "imu" : "noimu");
  viz::save_png(out.string(), panels, std::min<int>(5, static_cast<int>(panels.size())), 420, 380);
  return out.string();
}

/// Fig. 2: M(tau) sweeps (aquaev tau-curve children) at three times for three scenarios.
std::string figure_tau_curves(const fs::path& fig_dir, const std::string& self,
                              const std::vector<Scenario>& picks, double duration_s) {
  std::vector<viz::Panel> panels;
  for (const auto& s : picks) {
    const fs::path dir = fig_dir / "tau_curve" / s.name;
    fs::create_directories(dir);
    const double d = duration_s > 0 ? duration_s : 20.0;
    if (!fs::exists(dir / "tau_curve.csv")) {
      suite::Job job;
      job.argv = {self,
                  "tau-curve",
                  "--input",
                  (s.data / "data.bag").string(),
                  "--out",
                  dir.string(),
                  "--count",
                  "40",
                  "--images",
                  "0",
                  "--at",
                  fmt::format("{:.2f}", 0.25 * d),
                  fmt::format("{:.2f}", 0.5 * d),
                  fmt::format("{:.2f}", 0.9 * d)};
      job.log = dir / "tau_curve.log";
      suite::run_jobs({job}, 1);
    }
    if (!fs::exists(dir / "tau_curve.csv")) continue;
    const auto csv = suite::read_csv(dir / "tau_curve.csv");
    const auto t = csv.numbers("t_s"), tau = csv.numbers("tau_ms"), m = csv.numbers("m");
    viz::Panel p;
    p.title = fmt::format("{}: M(tau)", s.name);
    p.xlabel = "tau [ms]";
    p.ylabel = "M";
    p.log_x = true;
    std::map<double, viz::Series> by_t;
    for (std::size_t i = 0; i < t.size(); ++i) {
      auto& ser = by_t[t[i]];
      ser.label = fmt::format("t = {:.1f} s", t[i]);
      ser.x.push_back(tau[i]);
      ser.y.push_back(m[i]);
    }
    for (auto& [_, ser] : by_t) p.series.push_back(ser);
    panels.push_back(p);
  }
  if (panels.empty()) return {};
  const fs::path out = fig_dir / "fig2_tau_curves.png";
  viz::save_png(out.string(), panels, static_cast<int>(panels.size()), 480, 380);
  return out.string();
}

/// Fig. 7: stereo matches with and without the disparity prior (aquaev tracks child).
std::string figure_matches(const fs::path& fig_dir, const std::string& self, const Scenario& s,
                           double duration_s, double tau_ms) {
  const fs::path out = fig_dir / "fig7_matches.png";
  if (!fs::exists(out)) {
    suite::Job job;
    const double at = std::min(4.0, 0.5 * (duration_s > 0 ? duration_s : 8.0));
    job.argv = {self,       "tracks",
                "--input",  (s.data / "data.bag").string(),
                "--calib",  (s.data / "calibration").string(),
                "--at",     fmt::format("{:.2f}", at),
                "--out",    out.string(),
                "--tau-ms", fmt::format("{:.1f}", tau_ms)};
    job.log = fig_dir / "fig7_matches.log";
    suite::run_jobs({job}, 1);
  }
  return fs::exists(out) ? out.string() : std::string();
}

// ---- stage 3 + 5: tables, stdout, report --------------------------------------------------------

std::vector<suite::TimingRow> timing_rows(const fs::path& root, const std::vector<Scenario>& list,
                                          bool have_rt) {
  std::vector<fs::path> rt, serial;
  for (const auto& s : list) {
    for (bool imu : {true, false}) {
      rt.push_back(suite::run_dir(root, {s.name, "full", imu, false}) / "diagnostics.csv");
      serial.push_back(suite::run_dir(root, {s.name, "full", imu, true}) / "diagnostics.csv");
    }
  }
  const auto& main = have_rt ? rt : serial;
  const std::string src = have_rt ? "full, real-time runs" : "full, serial runs";
  return {
      suite::average_column(main, "metric M(tau) (one evaluation)", "metric_ms", true, src),
      suite::average_column(main, "BO (stage 1, per call)", "bo_ms", true, src),
      suite::average_column(serial, "online search (one round, inline)", "search_ms", true,
                            "full, serial runs"),
      suite::average_column(main, "adaptive disparity prior", "prior_ms", true, src),
      suite::average_column(main, "front end", "frontend_ms", false, src + ", tracked frames"),
      suite::average_column(main, "back end", "backend_ms", false, src + ", tracked frames"),
      suite::average_column(main, "whole frame", "total_ms", false, src + ", tracked frames"),
  };
}

std::string fmt_opt(const std::optional<double>& v) {
  return v ? fmt::format("{:.3f}", *v) : std::string("–");
}

/// What one invocation runs: scenarios, configurations, IMU settings and the run list.
struct Plan {
  fs::path root;
  std::string self;  ///< this program (children are `self run ...`)
  std::vector<Scenario> scenarios;
  std::vector<SuiteConfig> configs, table_configs;
  std::vector<bool> imus;
  Scenario hardest;
  std::vector<RunSpec> specs, rt_specs;  ///< serial table runs; real-time-factor runs of `full`
};

/// The tables of one invocation, as written to DIR.
struct Tables {
  std::vector<RunResult> results, rt_results, all;
  std::string ablation_md, timing_md, rtf_md;
};

Plan make_plan(const SuiteArgs& a) {
  Plan p;
  p.self = fs::read_symlink("/proc/self/exe").string();
  p.root = a.out;
  fs::create_directories(p.root / "configs");
  for (const auto& c : suite::paper_configs())
    write_file(p.root / "configs" / (c.name + ".yaml"), c.yaml);
  p.scenarios = resolve_scenarios(a, a.data.empty() ? p.root / "data" : fs::path(a.data));
  if (a.data.empty()) simulate_missing(a, p.self, p.scenarios);
  for (const auto& s : p.scenarios) {
    if (!fs::exists(s.data / "data.bag"))
      throw InputError(fmt::format("bench suite: '{}' has no data.bag", s.data.string()));
  }
  p.configs = select_configs(a.configs);
  for (const auto& c : p.configs)
    if (c.in_table) p.table_configs.push_back(c);
  if (a.imu == "both" || a.imu == "on") p.imus.push_back(true);
  if (a.imu == "both" || a.imu == "off") p.imus.push_back(false);
  p.hardest = *std::max_element(
      p.scenarios.begin(), p.scenarios.end(), [](const Scenario& x, const Scenario& y) {
        return difficulty_score(x.data / "info.json") < difficulty_score(y.data / "info.json");
      });
  // Table runs (serial, reproducible); the figure-only config only on the hardest scenario.
  for (const auto& s : p.scenarios) {
    for (const auto& c : p.configs) {
      for (bool imu : p.imus) {
        if (!c.in_table && (s.name != p.hardest.name || !imu)) continue;
        p.specs.push_back({s.name, c.name, imu, true});
      }
    }
  }
  const bool want_full = std::any_of(p.configs.begin(), p.configs.end(),
                                     [](const SuiteConfig& c) { return c.name == "full"; });
  if (want_full && !a.no_rtf) {
    for (const auto& s : p.scenarios)
      for (bool imu : p.imus) p.rt_specs.push_back({s.name, "full", imu, false});
  }
  return p;
}

/// Runs what is not done yet: the table runs `--jobs` at a time, then the real-time runs.
void execute_runs(const SuiteArgs& a, const Plan& p) {
  auto jobs_for = [&](const std::vector<RunSpec>& list) {
    std::vector<suite::Job> jobs;
    for (const auto& spec : list) {
      const auto it = std::find_if(p.scenarios.begin(), p.scenarios.end(),
                                   [&](const Scenario& s) { return s.name == spec.scenario; });
      if (suite::run_done(suite::run_dir(p.root, spec), a.retry_failed)) continue;
      jobs.push_back(make_run_job(p.self, p.root, *it, spec, a.duration_s));
    }
    return jobs;
  };
  const auto jobs = jobs_for(p.specs);
  std::cerr << fmt::format("bench suite: {} table runs ({} to do), {} jobs in parallel\n",
                           p.specs.size(), jobs.size(), a.jobs);
  suite::run_jobs(jobs, a.jobs);
  const auto rt_jobs = jobs_for(p.rt_specs);
  std::cerr << fmt::format("bench suite: {} real-time-factor runs ({} to do), {} in parallel\n",
                           p.rt_specs.size(), rt_jobs.size(), a.rtf_jobs);
  suite::run_jobs(rt_jobs, a.rtf_jobs);
}

Tables write_tables(const SuiteArgs& a, const Plan& p) {
  Tables t;
  for (const auto& spec : p.specs)
    t.results.push_back(suite::read_run(suite::run_dir(p.root, spec), spec, a.min_coverage));
  for (const auto& spec : p.rt_specs)
    t.rt_results.push_back(suite::read_run(suite::run_dir(p.root, spec), spec, a.min_coverage));
  t.all = t.results;
  t.all.insert(t.all.end(), t.rt_results.begin(), t.rt_results.end());
  std::vector<std::string> names;
  for (const auto& s : p.scenarios) names.push_back(s.name);

  t.ablation_md = fmt::format(
      "# Ablation (paper Table I shape): ATE RMSE / S.D. [m]\n\n"
      "Serial (reproducible) runs, SE(3)-aligned ATE; {} s of each sequence{}. Bold: lowest RMSE "
      "of the row. ✗: failure: crash or non-zero exit, Rn = re-initialised n times, no ATE, or "
      "\"p % posed\" = poses on only p % of the time (fewer than {:.0f} %); a failed run's ATE, "
      "when it has one, is in brackets.\n\n",
      a.duration_s > 0 ? fmt::format("{:g}", a.duration_s) : std::string("all"),
      a.data.empty() ? "" : fmt::format(", data from {}", a.data), 100.0 * a.min_coverage);
  for (bool imu : p.imus) {
    t.ablation_md += fmt::format("## {}\n\n", imu ? "Stereo events + IMU" : "Stereo events only");
    t.ablation_md += suite::ablation_markdown(t.results, names, p.table_configs, imu) + "\n";
  }
  write_file(p.root / "table_ablation.md", t.ablation_md);
  write_file(p.root / "table_ablation.csv", suite::ablation_csv(t.all));

  t.timing_md =
      "# Timing (paper Table IV shape): mean time per call [ms]\n\n"
      "BO (stage 1) runs before the first initialisation and again before each "
      "re-initialisation (pipeline.bayes_opt_on_reinit); the online search runs on a worker thread "
      "in "
      "real-time mode, so its per-round cost is measured where it runs inline (serial runs). "
      "Front end, back end and whole frame: mean over tracked frames.\n\n" +
      suite::timing_markdown(timing_rows(p.root, p.scenarios, !t.rt_results.empty()));
  write_file(p.root / "table_timing.md", t.timing_md);

  std::vector<std::vector<std::string>> rtf_rows;
  for (const auto& r : t.all) {
    rtf_rows.push_back({r.spec.scenario, r.spec.config, r.spec.imu ? "on" : "off",
                        r.spec.serial ? "serial" : "real-time", fmt::format("{:.3f}", r.rtf),
                        fmt::format("{:.2f}", r.duration_s), r.failed ? r.reason : "ok"});
  }
  t.rtf_md = "# Real-time factor (processing time / data duration) per run\n\n" +
             suite::markdown_table(
                 {"Scenario", "config", "IMU", "mode", "RTF", "data [s]", "status"}, rtf_rows);
  write_file(p.root / "table_rtf.md", t.rtf_md);
  return t;
}

/// Median tau of a run's diagnostics (fallback when it has none).
double median_tau(const fs::path& diagnostics, double fallback) {
  if (!fs::exists(diagnostics)) return fallback;
  auto taus = suite::read_csv(diagnostics).numbers("tau_ms");
  std::erase_if(taus, [](double v) { return !std::isfinite(v); });
  if (taus.empty()) return fallback;
  std::nth_element(taus.begin(), taus.begin() + taus.size() / 2, taus.end());
  return taus[taus.size() / 2];
}

/// Every figure as (caption, PNG path); a figure whose runs are missing is left out.
std::vector<std::pair<std::string, std::string>> write_figures(const SuiteArgs& a, const Plan& p) {
  std::vector<std::pair<std::string, std::string>> figures;
  if (a.no_figures) return figures;
  const fs::path fig_dir = p.root / "figures";
  fs::create_directories(fig_dir);
  auto add = [&](const std::string& caption, const std::string& path) {
    if (!path.empty()) figures.emplace_back(caption, path);
  };
  const Scenario& hard = p.hardest;
  const fs::path hard_diag =
      suite::run_dir(p.root, {hard.name, "full", true, true}) / "diagnostics.csv";
  add(fmt::format("Fig. 6 (right): tau and ground-truth speed, {} (hardest), full system, IMU",
                  hard.name),
      figure_tau_speed(fig_dir, hard_diag, hard));
  auto by_score = p.scenarios;
  std::sort(by_score.begin(), by_score.end(), [](const Scenario& x, const Scenario& y) {
    return difficulty_score(x.data / "info.json") < difficulty_score(y.data / "info.json");
  });
  std::vector<Scenario> picks{by_score.front()};
  if (by_score.size() > 2) picks.push_back(by_score[by_score.size() / 2]);
  if (by_score.size() > 1) picks.push_back(by_score.back());
  add("Fig. 2: M(tau) sweeps at 25/50/90 % of the processed duration (easiest, median, hardest "
      "scenario)",
      figure_tau_curves(fig_dir, p.self, picks, a.duration_s));
  const double tau_med = median_tau(hard_diag, 20.0);
  add(fmt::format("Fig. 7: stereo matches on {} without (top) and with (bottom) the disparity "
                  "prior, tau {:.1f} ms (median tau of the full run)",
                  hard.name, tau_med),
      figure_matches(fig_dir, p.self, hard, a.duration_s, tau_med));
  add(fmt::format("Fig. 4: triangulated features per frame on {} with IMU", hard.name),
      figure_triangulated(fig_dir, p.root, hard));
  for (bool imu : p.imus)
    add(fmt::format("Trajectory top views, full system, {} (aligned estimate vs ground truth)",
                    imu ? "IMU" : "no IMU"),
        figure_trajectories(fig_dir, p.root, p.scenarios, imu));
  return figures;
}

/// DIR/report.html: tables and figures in one file, images base64-embedded.
void write_report(const SuiteArgs& a, const Plan& p, const Tables& t,
                  const std::vector<std::pair<std::string, std::string>>& figures, double wall) {
  std::string html =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>AquaEV suite report</title>\n"
      "<style>body{font-family:sans-serif;max-width:1400px;margin:auto}table{border-collapse:"
      "collapse;font-size:13px}td,th{border:1px solid #bbb;padding:3px 6px;text-align:right}"
      "td:first-child{text-align:left}img{max-width:100%}</style></head><body>\n";
  double child_wall = 0.0;
  for (const auto& r : t.all) {
    if (const auto st = suite::read_status(suite::run_dir(p.root, r.spec)))
      child_wall += st->wall_s;
  }
  html += fmt::format(
      "<h1>AquaEV benchmark suite: {}</h1>\n<p>{} scenarios, {} configurations, IMU {}; "
      "duration {}; {} runs taking {:.0f} s of child wall time in all (summed over runs, "
      "including earlier invocations this one resumed); this invocation took {:.0f} s.</p>\n",
      a.suite, p.scenarios.size(), p.table_configs.size(), a.imu,
      a.duration_s > 0 ? fmt::format("{:g} s", a.duration_s) : std::string("full"), t.all.size(),
      child_wall, wall);
  std::string cmdline = read_bytes("/proc/self/cmdline");
  std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
  html += "<p>Command: <code>" + suite::html_escape(cmdline) + "</code></p>\n";
  html += suite::markdown_to_html(t.ablation_md) + suite::markdown_to_html(t.timing_md);
  for (const auto& [caption, path] : figures) {
    html += fmt::format("<h2>{}</h2>\n<img alt=\"{}\" src=\"data:image/png;base64,{}\">\n", caption,
                        fs::path(path).filename().string(), suite::base64(read_bytes(path)));
  }
  html += suite::markdown_to_html(t.rtf_md) + "</body></html>\n";
  write_file(p.root / "report.html", html);
}

/// stdout: issue #7's per-scenario ATE of the full system and the RTF of every run.
void print_summary(const Plan& p, const Tables& t, double wall) {
  std::cout << "ATE of the full system (serial runs), rmse / S.D. [m]:\n";
  std::cout << fmt::format("{:<9} {:<42} {}\n", "scenario", "IMU", "no IMU");
  for (const auto& s : p.scenarios) {
    std::string cells[2];
    for (int k = 0; k < 2; ++k) {
      const bool imu = k == 0;
      const auto it = std::find_if(t.results.begin(), t.results.end(), [&](const RunResult& r) {
        return r.spec.scenario == s.name && r.spec.config == "full" && r.spec.imu == imu;
      });
      cells[k] = it == t.results.end()
                     ? std::string("-")
                     : fmt::format("{} / {}{}", fmt_opt(it->rmse_m), fmt_opt(it->sd_m),
                                   it->failed ? " [" + it->reason + "]" : "");
    }
    std::cout << fmt::format("{:<9} {:<42} {}\n", s.name, cells[0], cells[1]);
  }
  std::cout << "real-time factor per run (processing / data duration):\n";
  for (const auto& r : t.all) {
    std::cout << fmt::format("  {:<5} {:<20} {:<7} {:<10} rtf {:.3f}{}\n", r.spec.scenario,
                             r.spec.config, r.spec.imu ? "imu" : "no-imu",
                             r.spec.serial ? "serial" : "real-time", r.rtf,
                             r.failed ? "  [" + r.reason + "]" : "");
  }
  std::cout << fmt::format(
      "wrote {0}/table_ablation.md, table_ablation.csv, table_timing.md, table_rtf.md, "
      "figures/, report.html ({1:.0f} s)\n",
      p.root.string(), wall);
}

void run_suite(const SuiteArgs& a) {
  const auto t_start = std::chrono::steady_clock::now();
  const Plan plan = make_plan(a);
  execute_runs(a, plan);
  const Tables tables = write_tables(a, plan);
  const auto figures = write_figures(a, plan);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  write_report(a, plan, tables, figures, wall);
  print_summary(plan, tables, wall);
}

}  // namespace

void add_bench_suite(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "suite",
      "Run every scenario of a suite in the paper's Table I configurations (ESIO-like and ours at "
      "tau 20/50/80 ms, full system) with and without IMU, as independent `aquaev run` children; "
      "write DIR/table_ablation.md/.csv, table_timing.md, table_rtf.md, figures/ and report.html. "
      "Resumable: finished runs are skipped.");
  auto a = std::make_shared<SuiteArgs>();
  cmd->add_option("--suite", a->suite, "Scenario suite (config/scenarios/<suite>/) or one scenario")
      ->capture_default_str();
  cmd->add_option("--out,-o", a->out, "Output folder")->required();
  cmd->add_option("--jobs,-j", a->jobs, "Table runs in parallel")->check(CLI::Range(1, 64));
  cmd->add_option("--rtf-jobs", a->rtf_jobs,
                  "Real-time-factor runs in parallel (1 = measured one at a time)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--duration", a->duration_s,
                  "Seconds of each sequence to process (and to simulate without --data)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--data", a->data,
                  "Folder with one simulated dataset per scenario (<DATA>/<S>/data.bag ...); "
                  "default: simulate into DIR/data")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--scenarios", a->scenarios, "Comma-separated subset, e.g. S01,S05");
  cmd->add_option("--configs", a->configs,
                  "Comma-separated subset of esio_20,esio_50,esio_80,ours_20,ours_50,ours_80,full,"
                  "ours_50_first_only");
  cmd->add_option("--imu", a->imu, "IMU setting(s) to run")
      ->check(CLI::IsMember({"both", "on", "off"}))
      ->capture_default_str();
  cmd->add_option("--min-coverage", a->min_coverage,
                  "A run whose poses cover less than this fraction of the time (summary.json "
                  "coverage) fails")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--no-rtf", a->no_rtf, "Skip the non-serial real-time-factor runs of `full`");
  cmd->add_flag("--no-figures", a->no_figures, "Tables only");
  cmd->add_flag("--retry-failed", a->retry_failed, "Re-run runs whose child failed");
  cmd->callback([a] { run_suite(*a); });
}

}  // namespace aquaev::app
