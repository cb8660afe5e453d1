/// `aquaev_node_bench`: the live node's event-to-pose latency (arrival of a packet's last event to
/// the publication of its pose) on a simulated dataset played with `rosbag play` at a given rate,
/// in a fresh ROS master on a free port. Prints p50 / p99 / max per run, the lag, merged packets
/// and the event accounting from the node's summary.json.
///   aquaev simulate --scenario smoke --out /tmp/smoke
///   aquaev_node_bench --data /tmp/smoke [--rate 1] [--runs 3] [--view] [--config FILE]

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"

namespace {

struct Args {
  std::string data, config, work = "build/node_bench";
  double rate = 1.0;
  int runs = 1;
  bool view = false;
};

double get(const nlohmann::json& j, const char* a, const char* b) {
  const auto& v = j.at(a).at(b);
  return v.is_null() ? -1.0 : v.get<double>();
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  namespace h = aquaev::ros1::harness;
  CLI::App app{"Event-to-pose latency of aquaev_node on a simulated bag played at --rate."};
  Args a;
  app.add_option("--data", a.data,
                 "Folder written by `aquaev simulate` (data.bag, calibration/, gt.tum)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--rate", a.rate, "rosbag play rate (1 = real time)")->capture_default_str();
  app.add_option("--runs", a.runs, "Repetitions")->capture_default_str();
  app.add_option("--config", a.config, "AquaEV YAML configuration for the node");
  app.add_option("--work", a.work, "Folder for logs and outputs")->capture_default_str();
  app.add_flag("--view", a.view,
               "Also subscribe to every output (images, map, path), as rviz would");
  CLI11_PARSE(app, argc, argv);
  const fs::path data(a.data);

  std::printf("bag %s, rate %.2fx, %s\n", (data / "data.bag").c_str(), a.rate,
              a.view ? "all outputs subscribed" : "no subscriber (odometry published anyway)");
  std::printf("%4s %8s %8s %8s %8s %9s %7s %7s %7s %10s %10s\n", "run", "p50[ms]", "p99[ms]",
              "max[ms]", "samples", "lag99[ms]", "frames", "merged", "poses", "received", "unacct");
  int failures = 0;
  for (int run = 1; run <= a.runs; ++run) {
    h::SessionOptions o;
    o.work_dir = fs::path(a.work) / fmt::format("run{}", run);
    fs::remove_all(o.work_dir);
    o.node_program = AQUAEV_NODE_PATH;
    o.ros_package_path = AQUAEV_ROS_PACKAGE_PARENT;
    if (a.view) {
      o.listener_program = AQUAEV_LISTENER_PATH;
      o.listener_out = o.work_dir / "listener.json";
    }
    o.bag = data / "data.bag";
    o.topics = {"/davis_left/events", "/davis_right/events", "/davis_left/imu"};
    o.rate = a.rate;
    const fs::path out = o.work_dir / "out";
    o.node_params = {{"calib", (data / "calibration").string()},
                     {"out", out.string()},
                     {"gt", (data / "gt.tum").string()}};
    if (!a.config.empty()) o.node_params.emplace_back("config", a.config);
    const auto r = h::run_session(o);
    std::ifstream f(out / "summary.json");
    if (r.node_exit != 0 || !f) {
      std::printf("%4d node exit %d, no summary (see %s)\n", run, r.node_exit, r.node_log.c_str());
      ++failures;
      continue;
    }
    nlohmann::json s;
    f >> s;
    const auto& live = s.at("live");
    std::printf("%4d %8.2f %8.2f %8.2f %8d %9.2f %7d %7d %7d %10lld %10lld", run,
                get(live, "latency_ms", "p50"), get(live, "latency_ms", "p99"),
                get(live, "latency_ms", "max"), live.at("latency_ms").at("samples").get<int>(),
                get(live, "lag_ms", "p99"), live.at("frames").get<int>(),
                live.at("merged_packets").get<int>(), live.at("poses_published").get<int>(),
                live.at("events_received").get<long long>(),
                live.at("events_unaccounted").get<long long>());
    if (s.contains("ate_rmse_m"))
      std::printf("  ATE %.4f m (%.2f %%)", s["ate_rmse_m"].get<double>(),
                  100.0 * s["ate_rmse_m"].get<double>() / s["gt_path_length_m"].get<double>());
    std::printf("\n");
  }
  return failures == 0 ? 0 : 1;
}
