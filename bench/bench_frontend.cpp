/// Google Benchmark of the front end: one stereo frame (346x260, ~250 features, one core), the
/// disparity prior alone (Eqs. 17-19; the paper reports 0.020 ms) and the pyramid build.

#include <cstdint>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>

#include "aquaev/core/time.hpp"
#include "aquaev/frontend/disparity_prior.hpp"
#include "aquaev/frontend/frontend.hpp"
#include "aquaev/frontend/synthetic_scene.hpp"

namespace {

namespace fe = aquaev::frontend;
namespace syn = aquaev::frontend::synthetic;

/// A pre-rendered sequence of the first built-in scenario (wide baseline, periodic texture).
struct Fixture {
  syn::Scenario scenario = syn::builtin_scenarios().at(0);
  syn::Scene scene{scenario.scene};
  syn::Sequence seq = syn::render_sequence(scene, scenario.rate_hz, 12);
};

const Fixture& fixture() {
  static const Fixture f;  // read-only benchmark data, built once
  return f;
}

void BM_FrontendStereoFrame(benchmark::State& state) {
  cv::setNumThreads(1);
  const Fixture& f = fixture();
  fe::FrontendOptions o;
  o.stereo.prior = state.range(0) == 0 ? fe::PriorMode::kAdaptive : fe::PriorMode::kNone;
  o.stereo.initial_depth_m = f.scenario.initial_depth_m;
  fe::Frontend frontend(o, f.scene.rig());
  std::size_t k = 0;
  double features = 0;
  std::int64_t frames = 0;
  for (auto _ : state) {
    if (k == f.seq.t.size()) {  // wrap around: start the sequence again (not timed)
      state.PauseTiming();
      frontend.reset();
      k = 0;
      frontend.process(aquaev::from_seconds(f.seq.t[k]), f.seq.left[k], f.seq.right[k]);
      ++k;
      state.ResumeTiming();
    }
    const auto tracks =
        frontend.process(aquaev::from_seconds(f.seq.t[k]), f.seq.left[k], f.seq.right[k]);
    benchmark::DoNotOptimize(tracks.features.data());
    features += static_cast<double>(tracks.features.size());
    ++frames;
    ++k;
  }
  state.counters["features"] = features / static_cast<double>(std::max<std::int64_t>(frames, 1));
}
BENCHMARK(BM_FrontendStereoFrame)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("no_prior")
    ->Unit(benchmark::kMillisecond);

void BM_DisparityPrior(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::mt19937 rng(1);
  std::normal_distribution<float> d(50.F, 3.F);
  std::vector<std::uint64_t> ids(static_cast<std::size_t>(n));
  std::vector<Eigen::Vector2f> disp(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    ids[static_cast<std::size_t>(i)] = static_cast<std::uint64_t>(2 * i);
    disp[static_cast<std::size_t>(i)] = Eigen::Vector2f(d(rng), 0.1F * d(rng));
  }
  fe::DisparityPrior prior;
  prior.update(ids, disp);
  for (auto _ : state) {
    // One frame: look up every feature's prior (half have history), then write D_k back.
    float sum = 0.F;
    for (int i = 0; i < n; ++i) {
      const auto p = prior.prior(static_cast<std::uint64_t>(i));
      if (p) sum += p->x();
    }
    benchmark::DoNotOptimize(sum);
    prior.update(ids, disp);
  }
}
BENCHMARK(BM_DisparityPrior)->Arg(250)->Unit(benchmark::kMicrosecond);

void BM_BuildPyramid(benchmark::State& state) {
  cv::setNumThreads(1);
  const Fixture& f = fixture();
  const fe::PyramidSpec spec{15, 2};
  for (auto _ : state) {
    auto pyr = fe::build_pyramid(f.seq.left[0], spec);
    benchmark::DoNotOptimize(pyr.data());
  }
}
BENCHMARK(BM_BuildPyramid)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
