/// `aquaev bench cost` pieces: per-module sums from diagnostics.csv, the report's figures and
/// JSON keys, and the child runner's CPU time, peak RSS and CPU pinning.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <sched.h>

#include "suite/cost.hpp"
#include "suite/runner.hpp"
#include "suite/suite.hpp"

namespace aquaev::suite {
namespace {

namespace fs = std::filesystem;

Csv fake_diagnostics() {
  Csv c;
  c.header = {"t_s",       "total_ms", "events_ms", "speed_ms",    "tau_ctrl_ms", "bo_ms",
              "search_ms", "ts_ms",    "metric_ms", "frontend_ms", "prior_ms",    "backend_ms"};
  c.rows = {{"0", "10", "1", "0.5", "0.5", "0", "0", "2", "0.5", "3", "1", "2.5"},
            {"1", "20", "2", "1", "3", "2", "0", "4", "1", "6", "2", "3"}};
  return c;
}

double module(const std::vector<ModuleCost>& m, const std::string& name) {
  for (const auto& c : m) {
    if (c.name == name) return c.ms_per_data_s;
  }
  ADD_FAILURE() << name;
  return NAN;
}

TEST(BenchCost, ModuleSumsPerSecondOfData) {
  const auto m = module_costs(fake_diagnostics(), 2.0);
  EXPECT_DOUBLE_EQ(module(m, "process_total"), 15.0);
  EXPECT_DOUBLE_EQ(module(m, "denoise_and_surface_update"), 1.5);
  EXPECT_DOUBLE_EQ(module(m, "tau_controller"), 1.75);
  EXPECT_DOUBLE_EQ(module(m, "tau_bayes_opt"), 1.0);
  EXPECT_DOUBLE_EQ(module(m, "render_time_surfaces"), 2.25);  // ts_ms - metric_ms
  EXPECT_DOUBLE_EQ(module(m, "metric"), 0.75);
  EXPECT_DOUBLE_EQ(module(m, "frontend"), 4.5);
  EXPECT_DOUBLE_EQ(module(m, "backend"), 2.75);
  // 30 - (3 + 1.5 + 3.5 + 6 + 9 + 5.5) = 1.5 ms over 2 s.
  EXPECT_DOUBLE_EQ(module(m, "process_other"), 0.75);
}

TEST(BenchCost, OlderDiagnosticsWithoutTheNewColumnsGiveNull) {
  Csv c = fake_diagnostics();
  c.header[2] = "unknown";  // no events_ms: a binary from before the column
  const auto m = module_costs(c, 2.0);
  EXPECT_TRUE(std::isnan(module(m, "denoise_and_surface_update")));
  EXPECT_DOUBLE_EQ(module(m, "process_total"), 15.0);
  CostReport r;
  r.modules = m;
  r.data_s = 2.0;
  EXPECT_TRUE(r.to_json()["modules"]["denoise_and_surface_update"].is_null());
}

TEST(BenchCost, ReportFiguresAndJsonKeys) {
  CostReport r;
  r.data_s = 10.0;
  r.read_cpu_s = 1.0;
  r.one_core.name = "one_core";
  r.one_core.usage = ChildUsage{9.0, 2.0, 100.0};
  r.two_cores.name = "two_cores";
  r.two_cores.wall_s = 8.0;
  r.two_cores.usage = ChildUsage{10.0, 1.0, 150.0};
  r.modules = module_costs(fake_diagnostics(), 10.0);
  EXPECT_DOUBLE_EQ(r.cpu_s_per_data_s(), 1.1);
  EXPECT_DOUBLE_EQ(r.pipeline_cpu_s_per_data_s(), 1.0);
  EXPECT_DOUBLE_EQ(r.rtf_wall(), 0.8);
  const auto j = r.to_json();
  for (const char* k : {"cpu_s_per_data_s", "rtf_wall", "peak_rss_mb", "modules"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_DOUBLE_EQ(j["peak_rss_mb"].get<double>(), 150.0);
  EXPECT_DOUBLE_EQ(j["modules_share"]["process_total"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["modules_share"]["frontend"].get<double>(), 0.3);
  EXPECT_NE(r.text().find("1.100 CPU-s/s"), std::string::npos) << r.text();
}

TEST(BenchCost, RunnerReportsUsageAndPinsTheChild) {
  const fs::path log = fs::temp_directory_path() / "aquaev_test_bench_cost_pin.log";
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof(set), &set), 0);
  int cpu = 0;
  while (!CPU_ISSET(cpu, &set)) ++cpu;
  Job job;
  job.argv = {"/bin/sh", "-c",
              "grep Cpus_allowed_list /proc/self/status; i=0; while [ $i -lt 20000 ]; do "
              "i=$((i+1)); done"};
  job.log = log;
  job.cpus = {cpu};
  ChildUsage usage;
  int code = -1;
  job.on_usage = [&usage](const ChildUsage& u) { usage = u; };
  job.on_exit = [&code](int c, double) { code = c; };
  run_jobs({job}, 1);
  EXPECT_EQ(code, 0);
  EXPECT_GT(usage.cpu_s(), 0.0);
  EXPECT_GT(usage.max_rss_mb, 0.0);
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("Cpus_allowed_list:\t" + std::to_string(cpu) + "\n"), std::string::npos)
      << ss.str();
  fs::remove(log);
}

}  // namespace
}  // namespace aquaev::suite
