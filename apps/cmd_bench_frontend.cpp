/// `aquaev bench frontend`: stereo matching with vs. without the adaptive disparity prior on the
/// front end's synthetic scenarios (correct matches within 1 px, precision), and the per-frame
/// timings (disparity prior, whole front end) at 346x260 with ~250 features on one core.

#include <algorithm>
#include <ctime>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>

#include "aquaev/core/time.hpp"
#include "aquaev/frontend/frontend.hpp"
#include "aquaev/frontend/synthetic_scene.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"

#include "bench_util.hpp"
#include "commands.hpp"

namespace aquaev::app {
namespace {

namespace syn = frontend::synthetic;

struct BenchFrontendArgs {
  bool json = false;
  int repeat = 5;
  int threads = 1;
  std::string config;  ///< optional YAML whose frontend section replaces the defaults
};

frontend::FrontendOptions options_for(const frontend::FrontendOptions& base,
                                      frontend::PriorMode mode, double seed_depth) {
  frontend::FrontendOptions o = base;
  o.stereo.prior = mode;
  o.stereo.initial_depth_m = seed_depth;
  return o;
}

void run_bench_frontend(const BenchFrontendArgs& a) {
  cv::setNumThreads(a.threads);
  pipeline::Config cfg;
  if (!a.config.empty()) io::load_yaml_file(a.config, cfg);
  const frontend::FrontendOptions& base = cfg.frontend;
  nlohmann::json out;
  out["scenarios"] = nlohmann::json::array();
  std::vector<double> prior_ms, frontend_ms, frontend_cpu_ms;
  std::vector<double> features;
  for (const syn::Scenario& s : syn::builtin_scenarios()) {
    const syn::Scene scene(s.scene);
    const syn::Sequence seq = syn::render_sequence(scene, s.rate_hz, s.frames);
    const auto with = syn::run_sequence(
        scene, seq, options_for(base, frontend::PriorMode::kAdaptive, s.initial_depth_m));
    const auto without = syn::run_sequence(
        scene, seq, options_for(base, frontend::PriorMode::kNone, s.initial_depth_m));
    const auto seed0 =
        syn::run_sequence(scene, seq, options_for(base, frontend::PriorMode::kAdaptive, 0.0));
    nlohmann::json j;
    j["scenario"] = s.name;
    j["features"] = with.last.features;
    j["correct_with_prior"] = with.last.correct;
    j["correct_without_prior"] = without.last.correct;
    j["precision_with_prior"] = with.last.precision();
    j["precision_without_prior"] = without.last.precision();
    j["matched_with_prior"] = with.last.matched;
    j["matched_without_prior"] = without.last.matched;
    j["correct_with_prior_zero_seed"] = seed0.last.correct;
    j["precision_with_prior_zero_seed"] = seed0.last.precision();
    j["baseline_m"] = s.scene.baseline_m;
    j["depth_m"] = s.scene.depth_m;
    j["initial_depth_m"] = s.initial_depth_m;
    j["frames"] = s.frames;
    out["scenarios"].push_back(j);

    // Timing: the adaptive front end over the sequence, `repeat` times; the first frame of each
    // pass (all detections, no tracking) is left out of the medians.
    const auto opt = options_for(base, frontend::PriorMode::kAdaptive, s.initial_depth_m);
    for (int r = 0; r < a.repeat; ++r) {
      frontend::Frontend fe(opt, scene.rig());
      for (std::size_t k = 0; k < seq.t.size(); ++k) {
        const double c0 = thread_cpu_ms();
        fe.process(from_seconds(seq.t[k]), seq.left[k], seq.right[k]);
        const double c1 = thread_cpu_ms();
        if (k == 0) continue;
        prior_ms.push_back(fe.stats().stereo.prior_ms);
        frontend_ms.push_back(fe.stats().total_ms);
        frontend_cpu_ms.push_back(c1 - c0);
        features.push_back(fe.stats().features);
      }
    }
  }
  out["disparity_prior_ms"] = median(prior_ms);
  out["frontend_ms"] = median(frontend_ms);
  out["frontend_cpu_ms"] = median(frontend_cpu_ms);
  out["timed_frames"] = frontend_ms.size();
  out["features_per_timed_frame"] = median(features);
  out["image_size"] = "346x260";
  out["opencv_threads"] = a.threads;
  out["paper"] = {{"disparity_prior_ms", 0.020},
                  {"correct_with_prior", 167},
                  {"pairs_without_prior", 9},
                  {"features", 250}};

  if (a.json) {
    std::cout << out.dump(2) << '\n';
    return;
  }
  std::cout << fmt::format("{:<32} {:>8} {:>14} {:>14} {:>10} {:>10}\n", "scenario", "features",
                           "correct(prior)", "correct(none)", "prec(pr)", "prec(none)");
  for (const auto& j : out["scenarios"]) {
    std::cout << fmt::format(
        "{:<32} {:>8} {:>14} {:>14} {:>10.3f} {:>10.3f}\n", j["scenario"].get<std::string>(),
        j["features"].get<int>(), j["correct_with_prior"].get<int>(),
        j["correct_without_prior"].get<int>(), j["precision_with_prior"].get<double>(),
        j["precision_without_prior"].get<double>());
  }
  std::cout << fmt::format(
      "median per stereo frame ({} frames, {} OpenCV thread(s)): disparity prior {:.4f} ms "
      "(paper 0.020 ms), front end {:.3f} ms wall, {:.3f} ms CPU\n",
      frontend_ms.size(), a.threads, out["disparity_prior_ms"].get<double>(),
      out["frontend_ms"].get<double>(), out["frontend_cpu_ms"].get<double>());
}

}  // namespace

void add_bench_frontend(CLI::App& bench) {
  auto args = std::make_shared<BenchFrontendArgs>();
  CLI::App* cmd = bench.add_subcommand(
      "frontend",
      "Stereo matching with and without the adaptive disparity prior on synthetic wide-baseline "
      "scenes (correct = within 1 px of the true right pixel), and the front end's timings.");
  cmd->add_flag("--json", args->json, "Print one JSON document");
  cmd->add_option("--repeat", args->repeat, "Timing passes over each scenario")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--threads", args->threads, "OpenCV threads (1 = the single-core figure)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("-c,--config", args->config,
                  "Configuration YAML whose frontend section is used (prior mode and seed depth "
                  "are set per run)");
  cmd->callback([args] { run_bench_frontend(*args); });
}

}  // namespace aquaev::app
