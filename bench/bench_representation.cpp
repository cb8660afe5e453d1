/// Google Benchmark of the representation module at 346x260 (built-in moving-texture events):
/// TS render (Eq. 1), one M(tau) evaluation (Eqs. 2-6) at the default and the exact settings,
/// stage-1 BO (Eqs. 7-14) and one online search round (Eqs. 15-16).

#include <optional>

#include <benchmark/benchmark.h>

#include "aquaev/core/time.hpp"
#include "aquaev/representation/synthetic_events.hpp"
#include "aquaev/representation/tau_controller.hpp"

namespace rep = aquaev::representation;

namespace {

struct Data {
  rep::TimeSurface ts{346, 260};
  aquaev::TimeNs t_ref = aquaev::from_ms(100.0);
  Data() {
    rep::MovingTextureOptions o;
    o.duration_ms = 100.0;
    ts.update(rep::generate_moving_texture(o));
  }
};

const Data& data() {
  static const Data d;  // immutable test data, built once
  return d;
}

void BM_TsRender(benchmark::State& state) {
  const Data& d = data();
  cv::Mat img;
  for (auto _ : state) {
    d.ts.render(d.t_ref, 10.0, img);
    benchmark::DoNotOptimize(img.data);
  }
}
BENCHMARK(BM_TsRender)->Unit(benchmark::kMicrosecond);

void BM_Metric(benchmark::State& state, rep::MetricOptions o) {
  const Data& d = data();
  const cv::Mat img = d.ts.render(d.t_ref, 5.0);
  rep::TsMetric metric(o);
  for (auto _ : state) benchmark::DoNotOptimize(metric.evaluate(img).m);
}
rep::MetricOptions exact_options() {
  rep::MetricOptions o;
  o.sigma_g = 1.0;
  o.rho = 2.0;
  o.downscale = 1;
  return o;
}
BENCHMARK_CAPTURE(BM_Metric, default_half_res, rep::MetricOptions{})->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Metric, full_res_sigma1_rho2, exact_options())->Unit(benchmark::kMicrosecond);

void BM_BayesOpt(benchmark::State& state) {
  const Data& d = data();
  rep::TauOptions o;
  o.online.threaded = false;
  rep::TauController c(o);
  int evaluations = 0;
  for (auto _ : state) evaluations = c.run_bayes_opt(d.ts, d.t_ref).evaluations;
  state.counters["evaluations"] = evaluations;
}
BENCHMARK(BM_BayesOpt)->Unit(benchmark::kMillisecond);

void BM_OnlineRound(benchmark::State& state) {
  const Data& d = data();
  const rep::TauOptions o;
  rep::TauEvaluator eval;
  std::optional<rep::TimeSurface> snap;
  for (auto _ : state) {
    if (snap) {
      *snap = d.ts;
    } else {
      snap.emplace(d.ts);
    }
    const auto r = rep::run_search_round([&](double t) { return eval(*snap, d.t_ref, t); }, 10.0,
                                         o.online, o.tau_min_ms, o.tau_max_ms);
    benchmark::DoNotOptimize(r.tau_after_ms);
  }
}
BENCHMARK(BM_OnlineRound)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
