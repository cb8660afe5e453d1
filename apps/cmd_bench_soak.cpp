/// `aquaev bench soak`: the whole pipeline (pipeline::Odometry, default threaded mode) on the
/// simulator's stream for a long time, packet by packet (nothing written but the figures), with
/// the resident set size every `--every` seconds of data into DIR/soak.csv. Issue #16's check:
/// RSS at the end within 5 % of RSS after the first minute (docs/performance.md).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/odometry.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/simulator.hpp"

#include "commands.hpp"

namespace aquaev::app {

namespace {

namespace fs = std::filesystem;

struct SoakArgs {
  double minutes = 60.0, every_s = 10.0, max_growth = 0.05;
  /// Render step of the simulator [px] (events.max_pixel_motion_px; the render interval cap is
  /// scaled with it): coarser than the scenarios' 0.5 px so that an hour of data is affordable.
  double sim_pixel_motion_px = 2.0;
  std::string scenario = "smoke", out = "soak", config;
  bool no_imu = false;
};

/// Resident set size of this process [MB] (/proc/self/statm, second field, in pages).
double rss_mb() {
  std::ifstream in("/proc/self/statm");
  long size = 0, resident = 0;
  in >> size >> resident;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1 << 20);
}

void soak(const SoakArgs& a) {
  pipeline::Config config;
  if (!a.config.empty()) io::load_yaml_file(a.config, config);
  if (a.no_imu) config.backend.use_imu = false;
  sim::Scenario scenario = sim::load_scenario(a.scenario);
  scenario.duration_s = a.minutes * 60.0;
  if (a.sim_pixel_motion_px > 0) {
    const double k = a.sim_pixel_motion_px / scenario.events.max_pixel_motion_px;
    scenario.events.max_pixel_motion_px = a.sim_pixel_motion_px;
    scenario.events.max_render_interval_ms *= k;
  }
  sim::Simulator sim(scenario);
  sim.record_imu_biases(false);  // the soak's own generator must not grow either
  pipeline::Odometry odometry(config, sim.rig());

  const fs::path dir(a.out);
  fs::create_directories(dir);
  std::ofstream csv(dir / "soak.csv");
  if (!csv) throw InputError(fmt::format("cannot write '{}'", (dir / "soak.csv").string()));
  csv << "data_s,wall_s,rss_mb,archived_map_points,map_points_dropped,"
         "reinitialisations,tracking\n";
  const auto wall0 = std::chrono::steady_clock::now();
  double next_sample_s = 0.0, rss_first_min = -1.0, rss_last = 0.0, data_s = 0.0;
  int reinit = 0;
  bool tracking = false;
  std::fprintf(stderr, "soak: %s for %.1f min of data, RSS every %.0f s of data into %s\n",
               a.scenario.c_str(), a.minutes, a.every_s, (dir / "soak.csv").string().c_str());
  while (auto packet = sim.next_packet()) {
    const auto f = odometry.process(*packet);
    data_s = to_seconds(packet->t_ref_ns - sim.start_ns());
    if (f.tracked) {
      reinit = f.backend.reinitialisations;
      tracking = f.backend.state == backend::TrackingState::kTracking;
    }
    if (data_s + 1e-9 < next_sample_s && !sim.done()) continue;
    next_sample_s += a.every_s;
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    rss_last = rss_mb();
    if (rss_first_min < 0 && data_s >= 60.0 - 1e-6) rss_first_min = rss_last;
    csv << fmt::format("{:.3f},{:.1f},{:.2f},{},{},{},{}\n", data_s, wall, rss_last,
                       odometry.archived_map_points(), odometry.map_points_dropped(), reinit,
                       tracking ? 1 : 0)
        << std::flush;
    if (std::fmod(data_s + 1e-6, 60.0) < a.every_s)
      std::fprintf(stderr, "  %6.1f min of data, %6.1f min wall, RSS %.1f MB\n", data_s / 60.0,
                   wall / 60.0, rss_last);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double ratio = rss_first_min > 0 ? rss_last / rss_first_min : NAN;
  const bool ok = std::isfinite(ratio) && std::abs(ratio - 1.0) <= a.max_growth;
  nlohmann::ordered_json j{
      {"scenario", a.scenario},
      {"imu", !a.no_imu},
      {"data_s", data_s},
      {"wall_s", wall},
      {"rss_after_1min_mb",
       rss_first_min > 0 ? nlohmann::json(rss_first_min) : nlohmann::json(nullptr)},
      {"rss_end_mb", rss_last},
      {"ratio", std::isfinite(ratio) ? nlohmann::json(ratio) : nlohmann::json(nullptr)},
      {"max_growth", a.max_growth},
      {"within_bound", ok},
      {"reinitialisations", reinit},
      {"map_points_dropped", odometry.map_points_dropped()}};
  std::ofstream(dir / "soak.json") << j.dump(2) << "\n";
  std::cout << fmt::format(
      "soak {}: {:.1f} min of data in {:.1f} min wall; RSS after 1 min {:.1f} MB, at the end "
      "{:.1f} MB, ratio {:.4f} ({} {:.0f} %); re-initialisations {}, map points dropped {}\n",
      a.scenario, data_s / 60.0, wall / 60.0, rss_first_min, rss_last, ratio,
      ok ? "within" : "NOT within", 100 * a.max_growth, reinit, odometry.map_points_dropped());
  std::cout << fmt::format("outputs: {0}/soak.csv {0}/soak.json\n", dir.string());
  if (!std::isfinite(ratio))
    throw InputError("bench soak: less than a minute of data, no ratio (use --minutes >= 1)");
}

}  // namespace

void add_bench_soak(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "soak",
      "Memory over a long run: the simulator streamed through the whole pipeline (nothing "
      "written), RSS every --every s of data into OUT/soak.csv; checks RSS at the end against "
      "RSS after the first minute (docs/performance.md).");
  auto a = std::make_shared<SoakArgs>();
  cmd->add_option("--minutes", a->minutes, "Minutes of data (at most 60)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 60.0));
  cmd->add_option("--scenario", a->scenario,
                  "Scenario name or file (`aquaev simulate --help`); its duration is replaced")
      ->capture_default_str();
  cmd->add_option("--out,-o", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--every", a->every_s, "Seconds of data between RSS samples")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-growth", a->max_growth, "Allowed |RSS end / RSS at 1 min - 1|")
      ->capture_default_str();
  cmd->add_option("--sim-pixel-motion", a->sim_pixel_motion_px,
                  "Simulator render step [px] (scenario value 0.5; 0 keeps the scenario's); "
                  "coarser is cheaper")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--config,-c", a->config, "YAML configuration")->check(CLI::ExistingFile);
  cmd->add_flag("--no-imu", a->no_imu, "Stereo events only");
  cmd->callback([a] { soak(*a); });
}

}  // namespace aquaev::app
