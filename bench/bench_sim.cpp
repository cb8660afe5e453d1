/// Simulator speed: scene generation, one camera render, one event step, and whole packets of a
/// scenario (default uwe-sim/S05; AQUAEV_BENCH_SCENARIO overrides). Counters: data_s_per_wall_s
/// (seconds of data simulated per second of wall time) and events_per_s (both cameras, wall).

#include <chrono>
#include <cstdlib>
#include <string>

#include <benchmark/benchmark.h>

#include "aquaev/core/time.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/simulator.hpp"

namespace {

using aquaev::sim::Scenario;
using aquaev::sim::Simulator;

std::string bench_scenario() {
  const char* s = std::getenv("AQUAEV_BENCH_SCENARIO");
  return s && *s ? s : "uwe-sim/S05";
}

void BM_SceneBuild(benchmark::State& state) {
  const Scenario sc = aquaev::sim::load_scenario(bench_scenario());
  for (auto _ : state) {
    aquaev::sim::FloorScene scene(sc.scene, sc.water, 1);
    benchmark::DoNotOptimize(scene.albedo_texture().data());
  }
}
BENCHMARK(BM_SceneBuild)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_RenderCamera(benchmark::State& state) {
  Scenario sc = aquaev::sim::load_scenario(bench_scenario());
  sc.duration_s = 1.0;
  Simulator sim(sc);
  std::vector<float> out;
  aquaev::TimeNs t = sim.start_ns();
  for (auto _ : state) {
    t += 1'000'000;
    sim.render_log_intensity(aquaev::sim::kLeft, t, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["ns_per_pixel"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(out.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RenderCamera)->Unit(benchmark::kMillisecond);

void BM_Packets(benchmark::State& state) {
  Scenario sc = aquaev::sim::load_scenario(bench_scenario());
  sc.duration_s = 2.0;
  sc.threads = static_cast<int>(state.range(0));
  double data_s = 0, wall_s = 0;
  std::uint64_t events = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Simulator sim(sc);
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    while (auto p = sim.next_packet()) benchmark::DoNotOptimize(p->left.data());
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    data_s += aquaev::to_seconds(sim.end_ns() - sim.start_ns());
    events += sim.stats().events[0] + sim.stats().events[1];
  }
  state.counters["data_s_per_wall_s"] = data_s / wall_s;
  state.counters["events_per_s"] = static_cast<double>(events) / wall_s;
  state.counters["events_per_data_s_per_cam"] = 0.5 * static_cast<double>(events) / data_s;
}
BENCHMARK(BM_Packets)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
