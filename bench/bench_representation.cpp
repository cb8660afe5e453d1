/// Google Benchmark of the representation module at 346x260 (built-in moving-texture events):
/// TS render (Eq. 1), one M(tau) evaluation (Eqs. 2-6) at the default and the exact settings,
/// stage-1 BO (Eqs. 7-14) and one online search round (Eqs. 15-16); the per-event and per-packet
/// work: EventFilter::filter, TimeSurface::update and TimeSurface::normal_speed at event rates of
/// 0.2-2 M events/s per camera (counter ns_per_event).

#include <algorithm>
#include <map>
#include <optional>
#include <span>
#include <tuple>
#include <vector>

#include <benchmark/benchmark.h>

#include "aquaev/core/time.hpp"
#include "aquaev/representation/event_filter.hpp"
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

/// A moving-texture stream cut into 60 Hz packets: (width, height, vx [px/ms]) -> events.
struct Stream {
  int width = 0, height = 0;
  aquaev::EventArray events;
  std::vector<std::span<const aquaev::Event>> packets;
};
const Stream& stream(int width, int height, double vx) {
  static std::map<std::tuple<int, int, double>, Stream> cache;
  auto [it, fresh] = cache.try_emplace({width, height, vx});
  Stream& s = it->second;
  if (fresh) {
    rep::MovingTextureOptions o;
    o.width = width;
    o.height = height;
    o.vx_px_per_ms = vx;
    o.vy_px_per_ms = vx / 3.0;
    o.duration_ms = 200.0;
    s.width = width;
    s.height = height;
    s.events = rep::generate_moving_texture(o);
    const aquaev::TimeNs packet = aquaev::from_ms(1000.0 / 60.0);
    std::size_t begin = 0;
    for (aquaev::TimeNs end = packet; begin < s.events.size(); end += packet) {
      std::size_t stop = begin;
      while (stop < s.events.size() && s.events[stop].t_ns < end) ++stop;
      s.packets.emplace_back(s.events.data() + begin, stop - begin);
      begin = stop;
    }
  }
  return s;
}
/// The stream of a benchmark's arguments (width, height, vx in 1e-3 px/ms).
const Stream& stream(const benchmark::State& state) {
  return stream(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                static_cast<double>(state.range(2)) * 1e-3);
}
/// 346x260 at 0.3 px/ms (~2 M events/s) and 0.03 px/ms (~0.2 M/s), 640x480 at 0.1 px/ms.
void rates(benchmark::internal::Benchmark* b) {
  b->Args({346, 260, 300})->Args({346, 260, 30})->Args({640, 480, 100});
  b->Unit(benchmark::kMicrosecond);
}
void set_rates(benchmark::State& state, const Stream& s) {
  const auto n = static_cast<double>(s.events.size());
  state.counters["ns_per_event"] = benchmark::Counter(
      n * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["Mev_per_s_data"] = n / 0.2 * 1e-6;
}

/// EventFilter::filter (defaults: BA filter radius 1, same polarity, hot pixels) over 200 ms of
/// events in 60 Hz packets; the filter is reset (untimed) before each pass.
void BM_EventFilter(benchmark::State& state) {
  const Stream& s = stream(state);
  rep::EventFilter f(s.width, s.height);
  aquaev::EventArray out;
  out.reserve(s.events.size());
  std::uint64_t kept = 0;
  for (auto _ : state) {
    state.PauseTiming();
    f.reset();
    state.ResumeTiming();
    kept = 0;
    for (const auto& p : s.packets) {
      out.clear();
      kept += f.filter(p, out).kept;
    }
    benchmark::DoNotOptimize(out.data());
  }
  set_rates(state, s);
  state.counters["kept_fraction"] = static_cast<double>(kept) / s.events.size();
}
BENCHMARK(BM_EventFilter)->Apply(rates);

/// TimeSurface::update of the same packets (the surface is cleared, untimed, before each pass).
void BM_TsUpdate(benchmark::State& state) {
  const Stream& s = stream(state);
  rep::TimeSurface ts(s.width, s.height);
  for (auto _ : state) {
    state.PauseTiming();
    ts.clear();
    state.ResumeTiming();
    for (const auto& p : s.packets) ts.update(p);
    benchmark::DoNotOptimize(ts.events());
  }
  set_rates(state, s);
}
BENCHMARK(BM_TsUpdate)->Apply(rates);

/// TimeSurface::normal_speed (pipeline defaults: window 300 ms, step 2, 50 samples) at the end
/// of the 200 ms stream.
void BM_NormalSpeed(benchmark::State& state) {
  const Stream& s = stream(state);
  rep::TimeSurface ts(s.width, s.height);
  ts.update(s.events);
  const aquaev::TimeNs t_ref = aquaev::from_ms(200.0);
  int samples = 0;
  for (auto _ : state) {
    const auto v = ts.normal_speed(t_ref, 300.0, 2, 50);
    samples = v ? v->samples : 0;
    benchmark::DoNotOptimize(samples);
  }
  state.counters["samples"] = samples;
}
BENCHMARK(BM_NormalSpeed)->Apply(rates);

}  // namespace

BENCHMARK_MAIN();
