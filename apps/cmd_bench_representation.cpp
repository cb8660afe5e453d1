/// `aquaev bench representation`: median timings of the representation module at 346x260 on one
/// core (TS render, one metric evaluation, stage-1 BO, one online search round) on the built-in
/// moving-texture event stream, beside the paper's Table IV.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>

#include "aquaev/core/time.hpp"
#include "aquaev/representation/synthetic_events.hpp"
#include "aquaev/representation/tau_controller.hpp"

#include "bench_util.hpp"
#include "commands.hpp"

namespace aquaev::app {
namespace {

namespace rep = representation;

struct BenchRepresentationArgs {
  bool json = false;
  int repeat = 200;
  double speed = 0.3;
};

/// Median wall and thread-CPU milliseconds of fn over n calls.
template <class F>
std::pair<double, double> time_median(int n, F&& fn) {
  std::vector<double> wall, cpu;
  for (int i = 0; i < n; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    fn();
    cpu.push_back(thread_cpu_ms() - c0);
    wall.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return {median(wall), median(cpu)};
}

void run_bench_representation(const BenchRepresentationArgs& a) {
  cv::setNumThreads(1);
  rep::MovingTextureOptions scene;
  scene.vx_px_per_ms = a.speed;
  scene.vy_px_per_ms = a.speed / 3.0;
  scene.duration_ms = 100.0;
  const EventArray events = rep::generate_moving_texture(scene);
  rep::TimeSurface ts(scene.width, scene.height);
  ts.update(events);
  const TimeNs t_ref = from_ms(scene.duration_ms);
  const rep::RepresentationOptions options;

  volatile double sink = 0.0;
  cv::Mat image;
  const auto render = time_median(a.repeat, [&] { ts.render(t_ref, 10.0, image); });
  ts.render(t_ref, 5.0, image);
  rep::TsMetric metric(options.metric);
  const auto metric_t = time_median(a.repeat, [&] { sink = sink + metric.evaluate(image).m; });

  rep::TauOptions tau = options.tau;
  tau.online.threaded = false;
  rep::TauController controller(tau, options.metric);
  rep::BayesOptResult bo;
  const auto bo_t =
      time_median(std::max(5, a.repeat / 20), [&] { bo = controller.run_bayes_opt(ts, t_ref); });

  // One online round as the worker runs it: snapshot copy + centre + N candidates.
  rep::TauEvaluator evaluator(options.metric);
  std::optional<rep::TimeSurface> snapshot;
  rep::SearchRound round;
  const auto online_t = time_median(std::max(5, a.repeat / 10), [&] {
    if (snapshot) {
      *snapshot = ts;
    } else {
      snapshot.emplace(ts);
    }
    round = rep::run_search_round([&](double t) { return evaluator(*snapshot, t_ref, t); },
                                  bo.tau_ms, tau.online, tau.tau_min_ms, tau.tau_max_ms);
  });

  nlohmann::json out;
  out["ts_render_ms"] = render.first;
  out["metric_ms"] = metric_t.first;
  out["bo_ms"] = bo_t.first;
  out["bo_evaluations"] = bo.evaluations;
  out["online_search_ms"] = online_t.first;
  out["cpu"] = {{"ts_render_ms", render.second},
                {"metric_ms", metric_t.second},
                {"bo_ms", bo_t.second},
                {"online_search_ms", online_t.second}};
  out["bo_tau_ms"] = bo.tau_ms;
  out["online_candidates"] = tau.online.num_candidates;
  out["data"] = fmt::format(
      "built-in moving texture (representation/synthetic_events.hpp), {}x{}, {:.2f} px/ms, "
      "{} events in {:.0f} ms",
      scene.width, scene.height, a.speed, events.size(), scene.duration_ms);
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) > 0) out["load_average_1min"] = load[0];
  if (a.json) {
    std::cout << out.dump() << "\n";
    return;
  }
  std::cout << fmt::format(
      "representation, 346x260, one core ({})\n"
      "  step                 median wall [ms]  cpu [ms]  target  paper (i7-10875H)\n"
      "  TS render            {:>16.4f}  {:>8.4f}  <= 0.1  -\n"
      "  one metric eval      {:>16.4f}  {:>8.4f}  <= 0.15 0.740\n"
      "  BO (stage 1, total)  {:>16.4f}  {:>8.4f}  <= 8    46.415   ({} evaluations)\n"
      "  online search round  {:>16.4f}  {:>8.4f}  <= 3    15.844   ({} candidates + centre)\n",
      out["data"].get<std::string>(), render.first, render.second, metric_t.first, metric_t.second,
      bo_t.first, bo_t.second, bo.evaluations, online_t.first, online_t.second,
      tau.online.num_candidates);
}

}  // namespace

void add_bench_representation(CLI::App& bench) {
  auto args = std::make_shared<BenchRepresentationArgs>();
  CLI::App* cmd = bench.add_subcommand(
      "representation",
      "Median timings of TS rendering, one M(tau) evaluation, stage-1 BO and one online search "
      "round at 346x260 on one core, on the built-in moving-texture event stream.");
  cmd->add_flag("--json", args->json, "Print one JSON document");
  cmd->add_option("--repeat", args->repeat, "Timed calls of the fast steps (BO: repeat/20)")
      ->check(CLI::Range(5, 100000));
  cmd->add_option("--speed", args->speed, "Texture speed [px/ms]")->check(CLI::Range(0.01, 20.0));
  cmd->callback([args] { run_bench_representation(*args); });
}

}  // namespace aquaev::app
