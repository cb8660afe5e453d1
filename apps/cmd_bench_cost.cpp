/// `aquaev bench cost`: what the system costs on one input (issue #16). Two `aquaev run` children
/// (the default, threaded mode): one pinned to one core, giving CPU seconds of all its threads
/// per second of data, and one on every core, giving the wall real-time factor and the per-module
/// times of its diagnostics.csv; peak RSS of each from wait4. The input is also read once in this
/// process without the pipeline, to say how much of the CPU is reading (docs/performance.md).

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <sched.h>
#include <time.h>
#include <unistd.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"

#include "commands.hpp"
#include "suite/cost.hpp"
#include "suite/runner.hpp"
#include "suite/suite.hpp"

namespace aquaev::app {

namespace {

namespace fs = std::filesystem;

struct CostArgs {
  std::string input, calib, config, out, program, json;
  bool no_imu = false;
  bool serial = false;
  double duration_s = 0.0;
};

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Reads every packet of the input (up to duration_s of data) and nothing else.
void measure_reading(const CostArgs& a, suite::CostReport& r) {
  pipeline::Config config;
  if (!a.config.empty()) io::load_yaml_file(a.config, config);
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = process_cpu_s();
  auto source = io::open_event_source(a.input, config.input);
  TimeNs t_begin = -1;
  std::size_t events = 0;
  while (auto packet = source->next()) {
    if (t_begin < 0) t_begin = packet->t_ref_ns;
    if (a.duration_s > 0 && to_seconds(packet->t_ref_ns - t_begin) > a.duration_s) break;
    events += packet->left.size() + packet->right.size();
  }
  r.read_cpu_s = process_cpu_s() - cpu0;
  r.read_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::fprintf(stderr, "read the input alone: %zu events, %.2f CPU-s\n", events, r.read_cpu_s);
}

/// The first CPU this process may run on (the one-core child is pinned to it).
int first_cpu() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) {
    for (int c = 0; c < CPU_SETSIZE; ++c) {
      if (CPU_ISSET(c, &set)) return c;
    }
  }
  return 0;
}

suite::Job run_job(const CostArgs& a, const std::string& program, const fs::path& dir,
                   suite::CostRun& run, std::vector<int> cpus) {
  fs::create_directories(dir);
  suite::Job job;
  job.argv = {program, "run",   "--input",    a.input,  "--calib",
              a.calib, "--out", dir.string(), "--quiet"};
  if (a.no_imu) job.argv.emplace_back("--no-imu");
  if (a.serial) job.argv.emplace_back("--serial");
  if (!a.config.empty()) job.argv.insert(job.argv.end(), {"--config", a.config});
  if (a.duration_s > 0)
    job.argv.insert(job.argv.end(), {"--duration", fmt::format("{}", a.duration_s)});
  job.log = dir / "run.log";
  job.name = run.name;
  job.cpus = std::move(cpus);
  job.on_usage = [&run](const suite::ChildUsage& u) { run.usage = u; };
  job.on_exit = [&run](int code, double wall_s) {
    run.exit_code = code;
    run.wall_s = wall_s;
  };
  return job;
}

void read_summary(const fs::path& dir, suite::CostRun& run) {
  if (run.exit_code != 0)
    throw InputError(fmt::format("bench cost: the {} run exited with {} (see {})", run.name,
                                 run.exit_code, (dir / "run.log").string()));
  std::ifstream in(dir / "summary.json");
  if (!in) throw InputError(fmt::format("bench cost: no summary.json in '{}'", dir.string()));
  const auto j = nlohmann::json::parse(in);
  run.data_s = j.value("duration_s", 0.0);
  run.processing_s = j.value("processing_s", 0.0);
  run.frames = j.value("frames", 0);
  run.reinitialisations = j.value("reinitialisations", 0);
}

void bench_cost(const CostArgs& a, bool json_given) {
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string program = a.program.empty() ? self : fs::absolute(a.program).string();
  if (!fs::is_regular_file(program))
    throw InputError(fmt::format("bench cost: --program '{}' does not exist", a.program));
  const fs::path out = a.out.empty()
                           ? fs::temp_directory_path() / fmt::format("aquaev_cost_{}", ::getpid())
                           : fs::path(a.out);
  suite::CostReport r;
  r.input = a.input;
  r.program = program;
  r.imu = !a.no_imu;
  r.serial = a.serial;
  measure_reading(a, r);
  r.one_core.name = "one_core";
  r.two_cores.name = "two_cores";
  // One at a time: the runs must not share the cores.
  std::vector<suite::Job> jobs;
  jobs.push_back(run_job(a, program, out / "one_core", r.one_core, {first_cpu()}));
  jobs.push_back(run_job(a, program, out / "two_cores", r.two_cores, {}));
  std::fprintf(stderr, "running %s twice (one core, then every core) into %s\n", program.c_str(),
               out.string().c_str());
  suite::run_jobs(std::move(jobs), 1);
  read_summary(out / "one_core", r.one_core);
  read_summary(out / "two_cores", r.two_cores);
  r.data_s = r.two_cores.data_s;
  r.modules = suite::module_costs(suite::read_csv(out / "two_cores" / "diagnostics.csv"), r.data_s);

  const std::string json = r.to_json().dump(2) + "\n";
  {
    std::ofstream f(out / "cost.json");
    f << json;
  }
  if (json_given && a.json.empty()) {
    std::cout << json;
    return;
  }
  std::cout << r.text();
  if (!a.json.empty()) {
    std::ofstream f(a.json);
    if (!f) throw InputError(fmt::format("cannot write '{}'", a.json));
    f << json;
    std::cout << "wrote " << a.json << "\n";
  }
  std::cout << fmt::format("run folders and cost.json: {}\n", out.string());
}

}  // namespace

void add_bench_cost(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "cost",
      "What the system costs on one input: CPU s per s of data on one core (all threads), wall "
      "real-time factor on every core (default threaded mode), peak RSS and per-module times "
      "(two `aquaev run` children; docs/performance.md).");
  auto a = std::make_shared<CostArgs>();
  cmd->add_option("--input,-i", a->input, "Event input (as for `aquaev run`)")->required();
  cmd->add_option("--calib", a->calib, "Kalibr calibration folder or camchain file")->required();
  cmd->add_option("--config,-c", a->config, "YAML configuration passed to the runs")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-imu", a->no_imu, "Stereo events only");
  cmd->add_flag("--serial", a->serial,
                "Both runs with `aquaev run --serial`: the same work in every run (threaded CPU "
                "figures vary by about 20 % with the tau worker's scheduling)");
  cmd->add_option("--duration", a->duration_s, "Process at most this many seconds of data")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--json", a->json,
                  "Write the figures as JSON to FILE; without FILE print only the JSON")
      ->expected(0, 1);
  cmd->add_option("--out,-o", a->out,
                  "Folder for the two run folders and cost.json (default: a temporary folder)");
  cmd->add_option(
      "--program", a->program,
      "The aquaev binary to measure (default: this one), e.g. the code before a change");
  cmd->callback([a, cmd] { bench_cost(*a, cmd->count("--json") > 0); });
}

}  // namespace aquaev::app
