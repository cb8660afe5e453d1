#include "suite/robustness.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include <fmt/format.h>

#include "suite/suite.hpp"

namespace aquaev::suite {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string opt(const std::optional<double>& v, const char* format = "{:.6f}") {
  return v ? fmt::format(fmt::runtime(format), *v) : std::string();
}

std::string no_commas(std::string s) {
  std::replace(s.begin(), s.end(), ',', ';');
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

double median_of(const std::vector<double>& v) { return percentile(v, 0.5); }

/// JSON number, or null for NaN.
nlohmann::ordered_json number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

std::string failures_text(const std::vector<FailureEvent>& failures) {
  std::string out;
  for (const auto& f : failures)
    out += fmt::format("{}{:.2f} s: {}", out.empty() ? "" : " | ", f.t_s, f.reason);
  return out;
}

}  // namespace

std::string mode_name(Mode mode) { return mode == Mode::kImu ? "imu" : "events_only"; }

std::vector<FailureEvent> read_failures(const fs::path& diagnostics, double t0_s) {
  std::vector<FailureEvent> out;
  std::ifstream in(diagnostics);
  std::string line;
  if (!in || !std::getline(in, line)) return out;
  const auto header = split_csv_line(line);
  const auto it = std::find(header.begin(), header.end(), "failure");
  if (it == header.end() || header.empty() || header.front() != "t_s") return out;
  const auto col = static_cast<std::size_t>(it - header.begin());
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto cells = split_csv_line(line);
    if (cells.size() < header.size()) continue;              // a torn last line
    const std::size_t extra = cells.size() - header.size();  // commas inside the failure text
    std::string reason = cells[col];
    for (std::size_t k = 1; k <= extra; ++k) reason += "," + cells[col + k];
    if (reason.empty()) continue;
    double t = kNaN;
    try {
      t = std::stod(cells[0]) - t0_s;
    } catch (const std::exception&) {
    }
    out.push_back({t, reason});
  }
  return out;
}

std::optional<double> RobustRun::ate_pct() const {
  if (!ate_rmse_m || !path_length_m || *path_length_m <= 0.0) return std::nullopt;
  return 100.0 * *ate_rmse_m / *path_length_m;
}

std::optional<double> RobustRun::ate_time_pct() const {
  if (!ate_time_rmse_m || !path_length_m || *path_length_m <= 0.0) return std::nullopt;
  return 100.0 * *ate_time_rmse_m / *path_length_m;
}

RobustRun read_robust_run(const fs::path& dir, std::int64_t seed, Mode mode, double min_coverage,
                          double t0_s) {
  RobustRun r;
  r.seed = seed;
  r.mode = mode;
  const RunFolder folder = read_run_folder(dir);
  r.present = folder.present;
  auto fail = [&r](const std::string& why) {
    r.failed = true;
    r.reason = r.reason.empty() ? why : r.reason + "; " + why;
  };
  if (!r.present) {
    fail("not run");
    return r;
  }
  if (folder.status) {
    r.exit_code = folder.status->exit_code;
    r.wall_s = folder.status->wall_s;
  }
  for (const auto& p : folder.problems) fail(p);
  r.failures = read_failures(dir / "diagnostics.csv", t0_s);
  if (!folder.summary) return r;
  const nlohmann::json& j = *folder.summary;
  r.frames = j.value("frames", 0);
  r.poses = j.value("poses", 0);
  r.reinitialisations = j.value("reinitialisations", 0);
  r.realtime_factor = j.value("realtime_factor", 0.0);
  auto get = [&j](const char* key) -> std::optional<double> {
    if (!j.contains(key) || !j[key].is_number()) return std::nullopt;
    return j[key].get<double>();
  };
  r.ate_rmse_m = get("ate_rmse_m");
  r.ate_time_rmse_m = get("ate_time_rmse_m");
  r.path_length_m = get("gt_path_length_m");
  r.coverage = get("coverage");
  r.first_pose_s = get("first_pose_s");
  if (!r.ate_rmse_m) fail("no ATE");
  if (!r.coverage) {
    fail("no coverage in summary.json");
  } else if (*r.coverage < min_coverage) {
    fail(fmt::format("coverage {:.2f} < {:.2f}", *r.coverage, min_coverage));
  }
  return r;
}

double percentile(std::vector<double> v, double q) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

nlohmann::ordered_json ModeStats::to_json() const {
  nlohmann::ordered_json j;
  j["runs"] = runs;
  j["failures"] = failures;
  j["reinitialisations"] = reinitialisations;
  j["runs_with_reinit"] = runs_with_reinit;
  j["ate_runs"] = ate_runs;
  j["ate_pct_median"] = number(ate_pct_median);
  j["ate_pct_p90"] = number(ate_pct_p90);
  j["ate_pct_max"] = number(ate_pct_max);
  j["ate_time_pct_median"] = number(ate_time_pct_median);
  j["ate_time_pct_p90"] = number(ate_time_pct_p90);
  j["ate_time_pct_max"] = number(ate_time_pct_max);
  j["first_pose_s_median"] = number(first_pose_s_median);
  j["coverage_median"] = number(coverage_median);
  return j;
}

ModeStats mode_stats(const std::vector<RobustRun>& runs, Mode mode) {
  ModeStats s;
  std::vector<double> ate, ate_time, first, coverage;
  for (const auto& r : runs) {
    if (r.mode != mode || !r.present) continue;
    ++s.runs;
    if (r.failed) ++s.failures;
    s.reinitialisations += r.reinitialisations;
    if (r.reinitialisations > 0) ++s.runs_with_reinit;
    if (!r.failed && r.ate_pct()) ate.push_back(*r.ate_pct());
    if (!r.failed && r.ate_time_pct()) ate_time.push_back(*r.ate_time_pct());
    if (r.first_pose_s) first.push_back(*r.first_pose_s);
    if (r.coverage) coverage.push_back(*r.coverage);
  }
  s.ate_runs = static_cast<int>(ate.size());
  // Median, p90 and max of one ATE list (NaN when empty).
  auto summarise = [](const std::vector<double>& v, double& median, double& p90, double& max) {
    median = median_of(v);
    p90 = percentile(v, 0.9);
    max = v.empty() ? kNaN : *std::max_element(v.begin(), v.end());
  };
  summarise(ate, s.ate_pct_median, s.ate_pct_p90, s.ate_pct_max);
  summarise(ate_time, s.ate_time_pct_median, s.ate_time_pct_p90, s.ate_time_pct_max);
  s.first_pose_s_median = median_of(first);
  s.coverage_median = median_of(coverage);
  return s;
}

std::string robustness_csv(const std::vector<SeedResult>& seeds) {
  std::vector<std::string> names;
  for (const auto& s : seeds) {
    for (const auto& [name, value] : s.parameters) {
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  std::string out = "seed";
  for (const auto& n : names) out += "," + n;
  out +=
      ",mode,status,ate_pct,ate_time_pct,ate_rmse_m,path_length_m,coverage,reinitialisations,"
      "first_pose_s,fail_reason,backend_failures,exit_code,wall_s,realtime_factor,frames,poses,"
      "events_per_camera_per_s\n";
  for (const auto& s : seeds) {
    std::string params;
    for (const auto& n : names) {
      const auto it = std::find_if(s.parameters.begin(), s.parameters.end(),
                                   [&](const auto& p) { return p.first == n; });
      params += it == s.parameters.end() ? "," : fmt::format(",{:.10g}", it->second);
    }
    for (const auto& r : s.runs) {
      out += fmt::format(
          "{}{},{},{},{},{},{},{},{},{},{},{},{},{},{:.1f},{:.4f},{},{},{}\n", s.seed, params,
          mode_name(r.mode), !r.present ? "missing" : (r.failed ? "failed" : "ok"),
          opt(r.ate_pct(), "{:.4f}"), opt(r.ate_time_pct(), "{:.4f}"), opt(r.ate_rmse_m),
          opt(r.path_length_m, "{:.4f}"), opt(r.coverage, "{:.4f}"), r.reinitialisations,
          opt(r.first_pose_s, "{:.4f}"), no_commas(r.reason), no_commas(failures_text(r.failures)),
          r.exit_code, r.wall_s, r.realtime_factor, r.frames, r.poses,
          opt(s.event_rate_per_camera_hz, "{:.0f}"));
    }
  }
  return out;
}

nlohmann::ordered_json robustness_json(const std::vector<SeedResult>& seeds,
                                       const nlohmann::ordered_json& meta) {
  std::vector<RobustRun> all;
  std::vector<double> sim_wall;
  std::vector<double> run_wall[2];
  for (const auto& s : seeds) {
    all.insert(all.end(), s.runs.begin(), s.runs.end());
    if (s.simulate_wall_s) sim_wall.push_back(*s.simulate_wall_s);
    for (const auto& r : s.runs)
      if (r.present) run_wall[r.mode == Mode::kImu ? 0 : 1].push_back(r.wall_s);
  }
  nlohmann::ordered_json j = meta;
  j["imu"] = mode_stats(all, Mode::kImu).to_json();
  j["events_only"] = mode_stats(all, Mode::kEventsOnly).to_json();
  j["timing"] = {{"simulate_wall_s_median", number(median_of(sim_wall))},
                 {"run_wall_s_median_imu", number(median_of(run_wall[0]))},
                 {"run_wall_s_median_events_only", number(median_of(run_wall[1]))}};
  return j;
}

std::string robustness_markdown(const std::vector<SeedResult>& seeds, const std::string& title,
                                const std::string& intro) {
  std::vector<RobustRun> all;
  for (const auto& s : seeds) all.insert(all.end(), s.runs.begin(), s.runs.end());
  auto f = [](double v, const char* format) {
    return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("–");
  };
  std::vector<std::vector<std::string>> rows;
  for (Mode m : {Mode::kImu, Mode::kEventsOnly}) {
    const ModeStats st = mode_stats(all, m);
    rows.push_back({mode_name(m), std::to_string(st.runs), std::to_string(st.failures),
                    fmt::format("{} ({} runs)", st.reinitialisations, st.runs_with_reinit),
                    f(st.ate_pct_median, "{:.2f}"), f(st.ate_pct_p90, "{:.2f}"),
                    f(st.ate_pct_max, "{:.2f}"), f(st.ate_time_pct_median, "{:.2f}"),
                    f(st.ate_time_pct_max, "{:.2f}"), f(st.first_pose_s_median, "{:.2f}"),
                    f(st.coverage_median, "{:.3f}")});
  }
  std::string md = "# " + title + "\n\n" + intro + "\n\n";
  md += markdown_table({"mode", "runs", "failures", "re-initialisations", "ATE % median",
                        "ATE % p90", "ATE % max", "time-weighted ATE % median", "time-weighted max",
                        "first pose [s] median", "coverage median"},
                       rows);
  md += "\n## Per seed\n\n";
  auto param = [](const SeedResult& s, const std::string& name, const char* format) {
    for (const auto& [n, v] : s.parameters)
      if (n == name) return fmt::format(fmt::runtime(format), v);
    return std::string("–");
  };
  auto cell = [](const RobustRun* r) {
    if (!r || !r->present) return std::string("–");
    std::string c = r->failed ? "✗ " + r->reason : "";
    if (r->ate_pct()) {
      c += r->failed ? fmt::format(" ({:.2f} %)", *r->ate_pct())
                     : fmt::format("{:.2f} %", *r->ate_pct());
    }
    if (!r->failed && r->coverage) c += fmt::format(", cov {:.2f}", *r->coverage);
    if (r->reinitialisations > 0) c += fmt::format(", R{}", r->reinitialisations);
    return c;
  };
  std::vector<std::vector<std::string>> seed_rows;
  for (const auto& s : seeds) {
    const RobustRun *imu = nullptr, *ev = nullptr;
    for (const auto& r : s.runs) (r.mode == Mode::kImu ? imu : ev) = &r;
    static const char* kShapes[] = {"line", "loop", "cross", "free"};
    const std::string shape_index = param(s, "motion.shape", "{:.0f}");
    const std::string shape =
        shape_index == "–" ? shape_index : kShapes[std::clamp(std::stoi(shape_index), 0, 3)];
    seed_rows.push_back(
        {std::to_string(s.seed), shape, param(s, "motion.speed_mps", "{:.2f}"),
         param(s, "motion.start_hover_s", "{:.1f}"), param(s, "motion.stops", "{:.0f}"),
         param(s, "water.light_level", "{:.2f}"), param(s, "events.ba_rate_at_light_hz", "{:.2f}"),
         param(s, "events.hot_pixels", "{:.0f}"), param(s, "camera.left.fx", "{:.0f}"),
         param(s, "rig.baseline_m", "{:.3f}"), param(s, "motion.altitude_m", "{:.2f}"),
         opt(s.event_rate_per_camera_hz ? std::optional<double>(*s.event_rate_per_camera_hz * 1e-6)
                                        : std::nullopt,
             "{:.3f}"),
         cell(imu), cell(ev)});
  }
  md += markdown_table(
      {"seed", "shape", "speed [m/s]", "hover [s]", "stops", "light", "BA [Hz/px]", "hot px",
       "f [px]", "baseline [m]", "altitude [m]", "Mev/s per camera", "IMU", "events only"},
      seed_rows);
  return md;
}

}  // namespace aquaev::suite
