// Camera models on DAVIS346 calibrations: per-point project / unproject and the per-pixel tables.
//   build/release/bench/bench_camera

#include <vector>

#include <benchmark/benchmark.h>

#include "aquaev/core/camera.hpp"

namespace {

using aquaev::CameraModel;

const aquaev::PinholeRadtan kRadtan(346, 260, 252.3, 251.8, 170.1, 128.6,
                                    {-0.352, 0.128, 4.1e-4, -2.7e-4});
const aquaev::PinholeEquidistant kEqui(346, 260, 201.6, 201.1, 172.8, 129.3,
                                       {-0.0213, 0.0046, -0.0031, 0.00072});

const CameraModel& camera(int which) {
  if (which == 0) return kRadtan;
  return kEqui;
}

/// Pixels on a grid over the whole image (corners included).
std::vector<Eigen::Vector2d> grid(const CameraModel& c) {
  std::vector<Eigen::Vector2d> px;
  for (int y = 0; y < c.height(); y += 5) {
    for (int x = 0; x < c.width(); x += 5) px.emplace_back(x, y);
  }
  return px;
}

void BM_Project(benchmark::State& state) {
  const auto& c = camera(static_cast<int>(state.range(0)));
  std::vector<Eigen::Vector3d> pts;
  for (const auto& uv : grid(c)) {
    Eigen::Vector3d b;
    if (c.unproject(uv, b)) pts.push_back(2.0 * b);
  }
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J;
  const bool with_jacobian = state.range(1) != 0;
  for (auto _ : state) {
    for (const auto& p : pts) {
      c.project(p, uv, with_jacobian ? &J : nullptr);
      benchmark::DoNotOptimize(uv);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(pts.size()));
  state.SetLabel(c.name() + (with_jacobian ? " +J" : ""));
}
BENCHMARK(BM_Project)->Args({0, 0})->Args({0, 1})->Args({1, 0})->Args({1, 1});

void BM_Unproject(benchmark::State& state) {
  const auto& c = camera(static_cast<int>(state.range(0)));
  const auto px = grid(c);
  Eigen::Vector3d b;
  for (auto _ : state) {
    for (const auto& uv : px) {
      c.unproject(uv, b);
      benchmark::DoNotOptimize(b);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(px.size()));
  state.SetLabel(c.name());
}
BENCHMARK(BM_Unproject)->Arg(0)->Arg(1);

void BM_UnprojectTable(benchmark::State& state) {
  const auto& c = camera(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(aquaev::make_unproject_table(c));
  state.SetLabel(c.name() + " 346x260");
  state.SetItemsProcessed(state.iterations() * c.width() * c.height());
}
BENCHMARK(BM_UnprojectTable)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_UndistortMap(benchmark::State& state) {
  const auto& c = camera(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(aquaev::make_undistort_map(c, c.K(), c.width(), c.height()));
  }
  state.SetLabel(c.name() + " 346x260");
  state.SetItemsProcessed(state.iterations() * c.width() * c.height());
}
BENCHMARK(BM_UndistortMap)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
