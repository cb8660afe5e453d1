/// `aquaev bench backend`: the back end alone on ground-truth tracks of a simulated scenario
/// (sim::IdealTracker: exact projections plus white pixel noise) with the simulator's IMU, at
/// several noise levels, with and without the IMU. The ATE it prints is what the estimator
/// achieves when the front end is perfect up to that noise; the gap to `aquaev run` on the same
/// scenario is the front end's share of the error (docs/backend.md).

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/ideal_run.hpp"

#include "commands.hpp"

namespace aquaev::app {
namespace {

struct BenchBackendArgs {
  std::string scenario = "smoke";
  double duration_s = 0.0;  ///< 0 = the scenario's
  std::vector<double> noise_px{0.0, 0.3, 1.0};
  int features = 150;
  std::string imu = "both";
  std::string config;  ///< optional YAML whose backend section is used
  bool json = false;
};

void run_bench_backend(const BenchBackendArgs& a) {
  pipeline::Config cfg;
  if (!a.config.empty()) io::load_yaml_file(a.config, cfg);
  sim::Scenario scenario = sim::load_scenario(a.scenario);
  if (a.duration_s > 0.0) scenario.duration_s = a.duration_s;
  std::vector<bool> modes;
  if (a.imu != "off") modes.push_back(true);
  if (a.imu != "on") modes.push_back(false);
  nlohmann::json out = nlohmann::json::array();
  if (!a.json) {
    std::cout << fmt::format("{} ({:.1f} s), {} ideal tracks per frame\n", a.scenario,
                             scenario.duration_s, a.features);
    std::cout << fmt::format("{:>9} {:>9} {:>12} {:>8} {:>12} {:>7}\n", "noise_px", "imu",
                             "ate_rmse_m", "%path", "poses", "reinit");
  }
  for (const double noise : a.noise_px) {
    for (const bool imu : modes) {
      sim::IdealTrackOptions t;
      t.features = a.features;
      t.pixel_noise_px = noise;
      backend::BackendOptions bo = cfg.backend;
      bo.use_imu = imu;
      const sim::IdealRunResult r = sim::run_backend_on_ideal_tracks(scenario, bo, t);
      const double pct = r.path_m > 0 ? 100.0 * r.ate_rmse_m / r.path_m : 0.0;
      out.push_back({{"noise_px", noise},
                     {"imu", imu},
                     {"ate_rmse_m", r.ate_rmse_m},
                     {"path_m", r.path_m},
                     {"poses", r.poses},
                     {"frames", r.frames},
                     {"reinitialisations", r.reinitialisations}});
      if (!a.json) {
        std::cout << fmt::format("{:>9.2f} {:>9} {:>12.5f} {:>7.2f}% {:>6}/{:<5} {:>7}\n", noise,
                                 imu ? "on" : "off", r.ate_rmse_m, pct, r.poses, r.frames,
                                 r.reinitialisations);
      }
    }
  }
  if (a.json) std::cout << out.dump(2) << '\n';
}

}  // namespace

void add_bench_backend(CLI::App& bench) {
  auto args = std::make_shared<BenchBackendArgs>();
  CLI::App* cmd = bench.add_subcommand(
      "backend",
      "The back end alone on ground-truth tracks of a simulated scenario (exact projections + "
      "white pixel noise, random track lengths) with the simulated IMU: ATE rmse per noise level, "
      "with and without IMU. Separates the estimator's error from the front end's.");
  cmd->add_option("--scenario", args->scenario, "Scenario name or YAML file (as `simulate`)");
  cmd->add_option("--duration", args->duration_s, "Seconds of data (0 = the scenario's)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--noise", args->noise_px, "Pixel noise levels [px]")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--features", args->features, "Tracks per frame")->check(CLI::Range(8, 5000));
  cmd->add_option("--imu", args->imu, "on | off | both")
      ->check(CLI::IsMember({"on", "off", "both"}));
  cmd->add_option("-c,--config", args->config, "Configuration YAML whose backend section is used");
  cmd->add_flag("--json", args->json, "Print one JSON array");
  cmd->callback([args] { run_bench_backend(*args); });
}

}  // namespace aquaev::app
