/// `aquaev simulate`: generate a simulated underwater stereo event dataset (docs/simulator.md).

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/params.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/simulator.hpp"

#include "commands.hpp"

namespace aquaev::app {

namespace {
struct SimulateArgs {
  std::string scenario;
  std::string out;
  double duration_s = -1.0;
  long long seed = -1;
  int threads = 0;
  bool no_bag = false;
  bool list = false;
  bool print = false;
  bool quiet = false;
  std::vector<double> preview;
};
}  // namespace

void add_simulate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "simulate",
      "Simulate a downward-looking stereo event camera + IMU over a pool floor and write "
      "DIR/data.bag "
      "(events 60 Hz, IMU 1000 Hz, ground-truth poses 120 Hz), DIR/gt.tum, DIR/calibration/ "
      "(Kalibr) and DIR/info.json. Scenarios: config/scenarios/*.yaml (e.g. smoke, uwe-sim/S05).");
  auto a = std::make_shared<SimulateArgs>();
  cmd->add_option("--scenario,-s", a->scenario, "Scenario name (e.g. uwe-sim/S05) or a .yaml file");
  cmd->add_option("--out,-o", a->out, "Output directory");
  cmd->add_option("--duration", a->duration_s, "Override the duration [s]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", a->seed, "Override the seed")->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", a->threads, "1 or 2 (same output either way)")
      ->check(CLI::Range(1, 2));
  cmd->add_option("--preview", a->preview,
                  "Also write preview PNGs (image | events | time surface) at these times [s]");
  cmd->add_flag("--no-bag", a->no_bag, "Write everything except data.bag");
  cmd->add_flag("--list", a->list, "List the available scenarios and exit");
  cmd->add_flag("--print", a->print, "Print the effective scenario as YAML and exit");
  cmd->add_flag("--quiet,-q", a->quiet, "No progress output");
  cmd->callback([a] {
    if (a->list) {
      for (const auto& n : sim::list_scenarios()) std::cout << n << '\n';
      return;
    }
    if (a->scenario.empty()) throw InputError("simulate: --scenario is required (see --list)");
    sim::Scenario sc = sim::load_scenario(a->scenario);
    if (a->duration_s > 0) sc.duration_s = a->duration_s;
    if (a->seed >= 0) sc.seed = a->seed;
    if (a->threads > 0) sc.threads = a->threads;
    if (a->print) {
      params::print_yaml(std::cout, sc);
      return;
    }
    if (a->out.empty()) throw InputError("simulate: --out DIR is required");
    sim::Simulator simulator(sc);
    sim::WriteOptions wo;
    wo.write_bag = !a->no_bag;
    wo.preview_times_s = a->preview;
    int last_pct = -1;
    if (!a->quiet) {
      wo.progress = [&last_pct](std::int64_t done, std::int64_t total) {
        const int pct = static_cast<int>(100 * done / std::max<std::int64_t>(1, total));
        if (pct / 10 != last_pct / 10) {
          std::fprintf(stderr, "\rsimulate: %3d%%", pct);
          std::fflush(stderr);
          last_pct = pct;
        }
      };
    }
    const auto info = sim::write_dataset(simulator, a->out, wo);
    if (!a->quiet) std::fprintf(stderr, "\n");
    if (!info.bag_written && !a->no_bag) {
      std::fprintf(stderr,
                   "simulate: warning: built without rosbag support, no data.bag written\n");
    }
    std::cout << fmt::format(
        "{}: {} ({}), {:.1f} s, path {:.2f} m, speed mean {:.2f} max {:.2f} m/s, events L {} R {} "
        "({:.2f} Mev/s per camera), wall {:.1f} s ({:.2f} s of data per s)\n",
        a->out, info.scenario, info.difficulty, info.duration_s, info.path_length_m,
        info.mean_speed_mps, info.max_speed_mps, info.events_left, info.events_right,
        0.5e-6 * static_cast<double>(info.events_left + info.events_right) / info.duration_s,
        info.wall_time_s, info.duration_s / std::max(1e-9, info.wall_time_s));
  });
}

}  // namespace aquaev::app
