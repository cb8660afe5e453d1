#include "suite/cost.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace aquaev::suite {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Sum of a column (NaN cells skipped); NaN when the column is absent.
double column_sum(const Csv& csv, const std::string& name) {
  if (csv.column(name) < 0) return kNaN;
  double s = 0.0;
  for (double v : csv.numbers(name)) {
    if (std::isfinite(v)) s += v;
  }
  return s;
}

/// NaN-aware a - b - c ...: NaN terms count as 0 (a missing column is a stage not timed apart).
double minus(double a, std::initializer_list<double> bs) {
  for (double b : bs) {
    if (std::isfinite(b)) a -= b;
  }
  return a;
}

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

std::vector<ModuleCost> module_costs(const Csv& d, double data_s) {
  const double events = column_sum(d, "events_ms"), speed = column_sum(d, "speed_ms"),
               tau = column_sum(d, "tau_ctrl_ms"), bo = column_sum(d, "bo_ms"),
               search = column_sum(d, "search_ms"), ts = column_sum(d, "ts_ms"),
               metric = column_sum(d, "metric_ms"), frontend = column_sum(d, "frontend_ms"),
               prior = column_sum(d, "prior_ms"), backend = column_sum(d, "backend_ms"),
               total = column_sum(d, "total_ms");
  const double render = minus(ts, {metric});
  const double other = minus(total, {events, speed, tau, ts, frontend, backend});
  const double per = data_s > 0 ? 1.0 / data_s : kNaN;
  return {
      {"denoise_and_surface_update", "denoising and time-surface update (events_ms)", events * per},
      {"image_speed", "image speed for tau and the denoiser (speed_ms)", speed * per},
      {"tau_controller", "tau controller call, BO and inline rounds included (tau_ctrl_ms)",
       tau * per},
      {"tau_bayes_opt", "of which stage 1 BO (bo_ms)", bo * per},
      {"tau_online_search", "of which online rounds applied (search_ms)", search * per},
      {"render_time_surfaces", "Eq. 1 left and right (ts_ms - metric_ms)", render * per},
      {"metric", "M(tau) of the left surface (metric_ms)", metric * per},
      {"frontend", "KLT and stereo matching (frontend_ms)", frontend * per},
      {"frontend_disparity_prior", "of which the adaptive disparity prior (prior_ms)", prior * per},
      {"backend", "estimator (backend_ms)", backend * per},
      {"process_other", "rest of Odometry::process (total_ms - the stages above)", other * per},
      {"process_total", "Odometry::process (total_ms)", total * per},
  };
}

double CostReport::cpu_s_per_data_s() const {
  return data_s > 0 ? one_core.usage.cpu_s() / data_s : kNaN;
}

double CostReport::pipeline_cpu_s_per_data_s() const {
  return data_s > 0 ? (one_core.usage.cpu_s() - read_cpu_s) / data_s : kNaN;
}

double CostReport::rtf_wall() const { return data_s > 0 ? two_cores.wall_s / data_s : kNaN; }

nlohmann::ordered_json CostReport::to_json() const {
  nlohmann::ordered_json j;
  j["cpu_s_per_data_s"] = number_or_null(cpu_s_per_data_s());
  j["rtf_wall"] = number_or_null(rtf_wall());
  j["peak_rss_mb"] = two_cores.usage.max_rss_mb;
  nlohmann::ordered_json m;
  for (const auto& c : modules) m[c.name] = number_or_null(c.ms_per_data_s);
  j["modules"] = m;
  j["modules_unit"] = "ms of the stage (wall, main thread, two-core run) per s of data";
  // Shares of Odometry::process: less sensitive to other load on the machine than the ms, which
  // include the time the main thread waited for a core.
  double total = kNaN;
  for (const auto& c : modules) {
    if (c.name == "process_total") total = c.ms_per_data_s;
  }
  nlohmann::ordered_json share;
  for (const auto& c : modules) share[c.name] = number_or_null(c.ms_per_data_s / total);
  j["modules_share"] = share;
  j["pipeline_cpu_s_per_data_s"] = number_or_null(pipeline_cpu_s_per_data_s());
  j["read_cpu_s_per_data_s"] = number_or_null(data_s > 0 ? read_cpu_s / data_s : kNaN);
  j["input"] = input;
  j["program"] = program;
  j["imu"] = imu;
  j["serial"] = serial;
  j["data_s"] = data_s;
  for (const CostRun* r : {&one_core, &two_cores}) {
    j["runs"][r->name] = {{"exit_code", r->exit_code},
                          {"wall_s", r->wall_s},
                          {"cpu_user_s", r->usage.user_s},
                          {"cpu_system_s", r->usage.system_s},
                          {"peak_rss_mb", r->usage.max_rss_mb},
                          {"data_s", r->data_s},
                          {"processing_s", r->processing_s},
                          {"frames", r->frames},
                          {"reinitialisations", r->reinitialisations}};
  }
  j["read_input"] = {{"cpu_s", read_cpu_s}, {"wall_s", read_wall_s}};
  return j;
}

std::string CostReport::text() const {
  std::string s = fmt::format("bench cost: {} ({}), {:.2f} s of data, program {}\n", input,
                              imu ? "IMU" : "events only", data_s, program);
  s += fmt::format(
      "  CPU per s of data, one core:   {:.3f} CPU-s/s (all threads, input reading included; "
      "without it {:.3f})\n",
      cpu_s_per_data_s(), pipeline_cpu_s_per_data_s());
  s +=
      fmt::format("  input reading alone:           {:.3f} CPU-s/s ({:.2f} CPU-s, {:.2f} s wall)\n",
                  data_s > 0 ? read_cpu_s / data_s : kNaN, read_cpu_s, read_wall_s);
  s += fmt::format(
      "  real-time factor, two cores:   {:.3f} (wall of the whole run / data; pipeline only "
      "{:.3f})\n",
      rtf_wall(), two_cores.data_s > 0 ? two_cores.processing_s / two_cores.data_s : kNaN);
  s += fmt::format("  peak RSS:                      {:.1f} MB (two cores), {:.1f} MB (one core)\n",
                   two_cores.usage.max_rss_mb, one_core.usage.max_rss_mb);
  s += "  per module (two-core run, ms of the stage per s of data, share of process()):\n";
  double total = kNaN;
  for (const auto& c : modules) {
    if (c.name == "process_total") total = c.ms_per_data_s;
  }
  for (const auto& c : modules) {
    s += std::isfinite(c.ms_per_data_s)
             ? fmt::format("    {:<28} {:9.1f} {:6.1f} %  {}\n", c.name, c.ms_per_data_s,
                           100.0 * c.ms_per_data_s / total, c.what)
             : fmt::format("    {:<28} {:>9} {:>8}  {}\n", c.name, "-", "", c.what);
  }
  return s;
}

}  // namespace aquaev::suite
