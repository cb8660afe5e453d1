// Back-end speed on the synthetic floor scene (FrameTracks + exact IMU, no front end): per-frame
// add_frame time and the back end's share of the real-time factor, for both modes and solve
// policies. Run: build/<dir>/bench/bench_backend
#include <chrono>

#include <Eigen/Geometry>
#include <benchmark/benchmark.h>

#include "aquaev/backend/estimator.hpp"

#include "backend_test_helpers.hpp"

using namespace aquaev;
using namespace aquaev::backend;

namespace {
/// range(0): fps; range(1): use_imu; range(2): solve_every_frame; range(3): max_landmarks.
void BM_BackendSequence(benchmark::State& state) {
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.fps = static_cast<double>(state.range(0));
  so.duration_s = 5.0;
  const test::SimData d = test::simulate(rig, so);
  BackendOptions opt;
  opt.use_imu = state.range(1) != 0;
  opt.solver.solve_every_frame = state.range(2) != 0;
  opt.window.max_landmarks = static_cast<int>(state.range(3));
  double total_s = 0.0, ate = 0.0, max_ms = 0.0;
  int valid = 0, reinit = 0;
  for (auto _ : state) {
    Estimator est(rig, opt);
    std::vector<Eigen::Vector3d> e, g;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < d.frames.size(); ++k) {
      const auto a = std::chrono::steady_clock::now();
      const FrameResult r = est.add_frame(d.frames[k], d.imu[k]);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
      max_ms = std::max(max_ms, ms);
      reinit = r.reinitialisations;
      if (r.pose_valid) {
        ++valid;
        e.push_back(r.T_w_b.translation());
        g.push_back(d.gt[k].translation());
      }
    }
    total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Eigen::Matrix3Xd A(3, e.size()), B(3, g.size());
    for (std::size_t i = 0; i < e.size(); ++i) {
      A.col(static_cast<Eigen::Index>(i)) = e[i];
      B.col(static_cast<Eigen::Index>(i)) = g[i];
    }
    const Eigen::Matrix4d T = Eigen::umeyama(A, B, false);
    double se = 0.0;
    for (std::size_t i = 0; i < e.size(); ++i) {
      se += (T.topLeftCorner<3, 3>() * e[i] + T.topRightCorner<3, 1>() - g[i]).squaredNorm();
    }
    ate = e.empty() ? -1.0 : std::sqrt(se / static_cast<double>(e.size()));
  }
  state.counters["ms_per_frame"] = 1e3 * total_s / static_cast<double>(d.frames.size());
  state.counters["max_ms"] = max_ms;
  state.counters["rtf_backend"] = total_s / so.duration_s;
  state.counters["ate_m"] = ate;
  state.counters["valid"] = valid;
  state.counters["frames"] = static_cast<double>(d.frames.size());
  state.counters["reinit"] = reinit;
}
}  // namespace

BENCHMARK(BM_BackendSequence)
    ->ArgNames({"fps", "imu", "every", "lms"})
    ->Args({60, 1, 1, 400})
    ->Args({60, 1, 1, 250})
    ->Args({60, 1, 0, 250})
    ->Args({60, 0, 0, 250})
    ->Args({60, 1, 0, 400})
    ->Args({60, 1, 0, 150})
    ->Args({60, 0, 1, 400})
    ->Args({60, 0, 1, 150})
    ->Args({30, 1, 1, 400})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
