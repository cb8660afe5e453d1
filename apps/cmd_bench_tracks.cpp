/// `aquaev bench tracks`: the front end's temporal tracks and stereo matches on a simulated
/// scenario against ground truth, at a fixed tau (sim::measure_track_error). The figures of
/// docs/frontend.md's drift tables come from here.

#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/track_error.hpp"

#include "commands.hpp"

namespace aquaev::app {
namespace {

struct BenchTracksArgs {
  std::string scenario = "smoke";
  double duration_s = 0.0;  ///< 0 = the scenario's
  double tau_ms = 20.0;
  std::string config;  ///< optional YAML whose frontend and time-surface sections are used
  bool json = false;
};

void run_bench_tracks(const BenchTracksArgs& a) {
  pipeline::Config cfg;
  if (!a.config.empty()) io::load_yaml_file(a.config, cfg);
  sim::Scenario scenario = sim::load_scenario(a.scenario);
  if (a.duration_s > 0.0) scenario.duration_s = a.duration_s;
  sim::TrackErrorOptions o;
  o.tau_ms = a.tau_ms;
  o.min_events_per_frame = cfg.pipeline.min_events_per_frame;
  o.denoise = cfg.representation.denoise;
  const sim::TrackErrorReport r =
      sim::measure_track_error(scenario, cfg.frontend, cfg.representation.time_surface, o);
  if (a.json) {
    nlohmann::json j{{"scenario", a.scenario},
                     {"duration_s", scenario.duration_s},
                     {"tau_ms", a.tau_ms},
                     {"frames", r.frames},
                     {"flow_ratio", r.flow_ratio},
                     {"flow_pairs", r.flow_pairs},
                     {"long_track_ratio", r.long_track_ratio},
                     {"long_tracks", r.long_tracks},
                     {"stereo_rms_px", r.stereo_rms_px},
                     {"stereo_matches", r.stereo_n},
                     {"stereo_outliers", r.stereo_outliers},
                     {"tracker",
                      {{"entering", r.entering},
                       {"klt_failed", r.klt_failed},
                       {"fb_rejected", r.fb_rejected},
                       {"static_rejected", r.static_rejected},
                       {"ransac_rejected", r.ransac_rejected},
                       {"thinned", r.thinned},
                       {"detected", r.detected}}}};
    j["by_age"] = nlohmann::json::array();
    for (const auto& b : r.by_age) {
      j["by_age"].push_back(
          {{"age_from", b.age_from}, {"age_to", b.age_to}, {"rms_px", b.rms_px}, {"n", b.n}});
    }
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::cout << fmt::format("{} ({:.1f} s), tau {:.1f} ms, {} frames\n", a.scenario,
                           scenario.duration_s, a.tau_ms, r.frames);
  std::cout << fmt::format(
      "frame-to-frame flow, observed / true: {:.3f} ({} pairs)\n"
      "long tracks (age >= {}), displacement observed / true: {:.3f} ({} samples)\n"
      "stereo against truth: rms {:.3f} px, {} of {} beyond {:.1f} px\n",
      r.flow_ratio, r.flow_pairs, o.long_track_frames, r.long_track_ratio, r.long_tracks,
      r.stereo_rms_px, r.stereo_outliers, r.stereo_n, o.stereo_outlier_px);
  std::cout << fmt::format(
      "tracker, summed over frames: {} entering; lost by KLT {}, forward-backward {}, static {}, "
      "RANSAC {}, thinned {}; detected {}\n",
      r.entering, r.klt_failed, r.fb_rejected, r.static_rejected, r.ransac_rejected, r.thinned,
      r.detected);
  std::cout << "track error against the first sighting's floor point, by age [frames]:\n";
  for (const auto& b : r.by_age) {
    const std::string ages = b.age_to < 0 ? fmt::format("{:>3}+     ", b.age_from)
                                          : fmt::format("{:>3}-{:<3}  ", b.age_from, b.age_to);
    std::cout << fmt::format("  {} rms {:6.3f} px  (n={})\n", ages, b.rms_px, b.n);
  }
}

}  // namespace

void add_bench_tracks(CLI::App& bench) {
  auto args = std::make_shared<BenchTracksArgs>();
  CLI::App* cmd = bench.add_subcommand(
      "tracks",
      "The front end's tracks on a simulated scenario against ground truth at a fixed tau: "
      "frame-to-frame flow bias, track error by age, long-track displacement ratio, stereo error "
      "(the drift tables of docs/frontend.md).");
  cmd->add_option("--scenario", args->scenario, "Scenario name or YAML file (as `simulate`)");
  cmd->add_option("--duration", args->duration_s, "Seconds of data (0 = the scenario's)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--tau-ms", args->tau_ms, "Fixed time-surface decay [ms]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("-c,--config", args->config,
                  "Configuration YAML whose frontend, representation.time_surface and "
                  "pipeline.min_events_per_frame are used");
  cmd->add_flag("--json", args->json, "Print one JSON document");
  cmd->callback([args] { run_bench_tracks(*args); });
}

}  // namespace aquaev::app
