/// The live node on a simulated bag: each test starts its own ROS master on a free port, the node
/// (through `roslaunch` of ros/aquaev.launch, or directly), a listener subscribed to every output,
/// and `rosbag play` of the smoke scenario's bag (3 s), then stops the node with SIGINT and checks
/// what was published and written. Every process is stopped by the harness even when a check
/// fails (and killed by the kernel if this test process dies).
///
/// The bag is simulated once per build tree into <build>/tests/ros/smoke (about 10 s of CPU).

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <thread>
#include <utility>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "aquaev/eval/metrics.hpp"
#include "aquaev/eval/trajectory.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/run.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/simulator.hpp"

#include "harness.hpp"

namespace aquaev {
namespace {

namespace fs = std::filesystem;
namespace h = ros1::harness;

/// The smoke e2e test's bound for the whole trajectory with the IMU, the levelled start's
/// bootstrap second included (test_e2e_smoke.cpp explains it): `aquaev run` on this bag gives
/// 2.33 % of the path (1.21 % from 1.17 s on, where the code before issue #13 started with 1.24 %).
constexpr double kAteBound = 0.03;

const fs::path kBuild = AQUAEV_BINARY_DIR;

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  if (!f) throw std::runtime_error("cannot read " + p.string());
  nlohmann::json j;
  f >> j;
  return j;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// <build>/tests/ros/smoke, simulated on first use (into a private folder renamed into place, so
/// tests running at the same time never see half a dataset).
fs::path smoke_data() {
  const fs::path dir = kBuild / "tests" / "ros" / "smoke";
  if (fs::exists(dir / "info.json")) return dir;
  const fs::path tmp = kBuild / "tests" / "ros" / ("smoke.tmp." + std::to_string(::getpid()));
  fs::remove_all(tmp);
  sim::Simulator simulator(sim::load_scenario("smoke"));
  sim::write_dataset(simulator, tmp);
  std::error_code ec;
  fs::rename(tmp, dir, ec);  // fails when another test was first: theirs is complete
  if (ec) fs::remove_all(tmp);
  return dir;
}

class RosNode : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* p : {"rosmaster", "rosbag", "roslaunch", "setpriv"}) {
      if (h::find_program(p).empty())
        GTEST_SKIP() << p << " not found: install the ROS packages with scripts/install-deps.sh";
    }
    if (!io::bag_support_available()) GTEST_SKIP() << "built without rosbag: cannot write the bag";
    data_ = smoke_data();
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    work_ = kBuild / "tests" / "ros" / "work" / info->name();
    fs::remove_all(work_);
    fs::create_directories(work_);
  }

  h::SessionOptions session(double rate, bool launch) const {
    h::SessionOptions o;
    o.work_dir = work_;
    o.node_program = AQUAEV_NODE_PATH;
    o.ros_package_path = AQUAEV_ROS_PACKAGE_PARENT;
    if (launch) o.launch_file = fs::path(AQUAEV_SOURCE_DIR) / "ros" / "aquaev.launch";
    o.listener_program = AQUAEV_LISTENER_PATH;
    o.listener_out = work_ / "listener.json";
    o.bag = data_ / "data.bag";
    o.topics = {"/davis_left/events", "/davis_right/events", "/davis_left/imu"};
    o.rate = rate;
    o.node_params = {{"calib", (data_ / "calibration").string()},
                     {"out", (work_ / "out").string()},
                     {"gt", (data_ / "gt.tum").string()}};
    // roslaunch starts the node in its own session: make it die with roslaunch, whatever happens.
    if (launch) o.node_params.emplace_back("launch_prefix", "setpriv --pdeathsig KILL");
    o.node_params.insert(o.node_params.end(), extra_params_.begin(), extra_params_.end());
    return o;
  }

  /// Checks every run must pass; returns the node's summary.json.
  nlohmann::json check_run(const h::SessionResult& r) const {
    EXPECT_EQ(r.play_exit, 0) << slurp(r.play_log);
    EXPECT_EQ(r.node_exit, 0) << slurp(r.node_log);
    EXPECT_EQ(r.listener_exit, 0) << slurp(r.listener_log);
    const fs::path out = work_ / "out";
    for (const char* f : {"trajectory.tum", "diagnostics.csv", "map.ply", "summary.json"})
      EXPECT_TRUE(fs::exists(out / f)) << f << " missing; node log:\n" << slurp(r.node_log);
    const auto s = read_json(out / "summary.json");
    const auto& live = s.at("live");
    const auto info = read_json(data_ / "info.json");
    const auto bag_events =
        info["events"]["left"].get<std::uint64_t>() + info["events"]["right"].get<std::uint64_t>();
    // Every event of the bag arrived, and every one is accounted for: none dropped.
    EXPECT_EQ(live["events_received"].get<std::uint64_t>(), bag_events);
    EXPECT_EQ(live["events_unaccounted"].get<std::int64_t>(), 0);
    EXPECT_EQ(live["events_dropped_late"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(live["lost_messages"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(live["events_queued"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(
        live["events_processed"].get<std::uint64_t>() + live["events_reduced"].get<std::uint64_t>(),
        bag_events);
    EXPECT_EQ(live["messages"]["left"].get<int>(), info["event_messages_per_camera"].get<int>());
    EXPECT_EQ(live["messages"]["imu"].get<int>(), info["imu_samples"].get<int>());
    EXPECT_EQ(live["imu_samples_processed"].get<int>(), info["imu_samples"].get<int>());
    // Each packet went out alone or inside a merged frame.
    EXPECT_EQ(live["frames"].get<int>() - live["merged_frames"].get<int>() +
                  live["merged_packets"].get<int>(),
              live["packets"].get<int>());
    // Lag of every frame but those cut when the input ended (they waited for data that never came).
    EXPECT_EQ(live["lag_ms"]["samples"].get<int>(),
              live["frames"].get<int>() - live["frames_at_end"].get<int>());
    // trajectory.tum holds the published poses (one line each).
    std::ifstream traj(out / "trajectory.tum");
    int lines = 0;
    for (std::string line; std::getline(traj, line);)
      lines += line.empty() || line[0] == '#' ? 0 : 1;
    EXPECT_EQ(lines, live["poses_published"].get<int>());
    std::printf(
        "rate %.0fx: %d packets -> %d frames (%d merged frames holding %d packets, %d reductions), "
        "%d poses; events %llu received, %llu processed, %llu reduced; lag p50 %s p99 %s ms; "
        "latency p50 %s p99 %s max %s ms (%d samples); wall %.1f s\n",
        session_rate_, live["packets"].get<int>(), live["frames"].get<int>(),
        live["merged_frames"].get<int>(), live["merged_packets"].get<int>(),
        live["reductions"].get<int>(), live["poses_published"].get<int>(),
        static_cast<unsigned long long>(live["events_received"].get<std::uint64_t>()),
        static_cast<unsigned long long>(live["events_processed"].get<std::uint64_t>()),
        static_cast<unsigned long long>(live["events_reduced"].get<std::uint64_t>()),
        live["lag_ms"]["p50"].dump().c_str(), live["lag_ms"]["p99"].dump().c_str(),
        live["latency_ms"]["p50"].dump().c_str(), live["latency_ms"]["p99"].dump().c_str(),
        live["latency_ms"]["max"].dump().c_str(), live["latency_ms"]["samples"].get<int>(),
        r.wall_s);
    return s;
  }

  /// A session at `rate`; the node's summary.json and the listener's JSON, or nullopt when a
  /// check of check_run() failed.
  std::optional<std::pair<nlohmann::json, nlohmann::json>> run_live(double rate, bool launch) {
    session_rate_ = rate;
    const auto r = h::run_session(session(rate, launch));
    auto s = check_run(r);
    if (HasFailure()) return std::nullopt;
    return std::make_pair(std::move(s), read_json(work_ / "listener.json"));
  }

  /// The odometry's covariances (docs/ros.md): while tracking, the pose's (and with the IMU the
  /// twist's) is symmetric positive definite; when unknown, element 0 is -1 and the rest 0.
  static void check_covariances(const nlohmann::json& listener) {
    const auto& covs = listener.at("covariances");
    ASSERT_EQ(covs.size(), listener.at("poses").size());
    int pose_known = 0, twist_known = 0;
    double max_sigma = 0.0;
    for (std::size_t k = 0; k < covs.size(); ++k) {
      for (const char* which : {"pose", "twist"}) {
        const auto v = covs[k].at(which).get<std::vector<double>>();
        ASSERT_EQ(v.size(), 36u);
        const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> C(v.data());
        if (C(0, 0) == -1.0) {
          EXPECT_EQ(C.cwiseAbs().sum(), 1.0) << which << " covariance of pose " << k;
          continue;
        }
        (std::string(which) == "pose" ? pose_known : twist_known) += 1;
        EXPECT_GT(C.norm(), 0.0) << which << " " << k;
        EXPECT_LE((C - C.transpose()).cwiseAbs().maxCoeff(), 1e-12 * C.cwiseAbs().maxCoeff())
            << which << " covariance of pose " << k << " not symmetric";
        const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(C);
        EXPECT_EQ(llt.info(), Eigen::Success)
            << which << " covariance of pose " << k << " not positive definite";
        if (std::string(which) == "pose")
          max_sigma = std::max(max_sigma, std::sqrt(C.topLeftCorner<3, 3>().trace()));
      }
    }
    // Unknown only where no solve gave the pose (the first frame of a start, coasting).
    EXPECT_GE(pose_known, static_cast<int>(0.9 * static_cast<double>(covs.size())));
    EXPECT_GE(twist_known, static_cast<int>(0.9 * static_cast<double>(covs.size())));
    std::printf(
        "odometry covariance: %d of %zu poses with one (twist %d), largest position sigma "
        "%.4f m\n",
        pose_known, covs.size(), twist_known, max_sigma);
  }

  fs::path data_, work_;
  double session_rate_ = 1.0;
  std::vector<std::pair<std::string, std::string>> extra_params_;  ///< more ~params for the node
};

TEST_F(RosNode, RoslaunchAtRealTimePublishesPosesMapImagesAndDiagnostics) {
  const auto run = run_live(1.0, /*launch=*/true);
  if (!run) return;
  const auto& [s, l] = *run;
  const auto& live = s["live"];

  // The outputs that do not need a pose: images of the sensor's size, diagnostics, static TF.
  const auto& c = l["counts"];
  for (const char* topic : {"time_surface/left", "time_surface/right", "tracks", "diagnostics"})
    EXPECT_GT(c.value(topic, 0), 0) << topic << " never published";
  const nlohmann::json none = nlohmann::json::object();
  const auto& last = l["last"];
  EXPECT_EQ(last.value("time_surface/left", none).value("width", 0), 346);
  EXPECT_EQ(last.value("time_surface/left", none).value("encoding", ""), "mono8");
  EXPECT_EQ(last.value("tracks", none).value("width", 0), 2 * 346);
  EXPECT_EQ(last.value("tracks", none).value("encoding", ""), "bgr8");
  EXPECT_GT(l["tf"].value("/tf_static:body->cam0", 0), 0);
  EXPECT_GT(l["tf"].value("/tf_static:body->cam1", 0), 0);
  for (const char* key :
       {"lag_ms", "latency_ms", "merged_packets", "events_received", "state", "tau_ms", "metric"}) {
    EXPECT_TRUE(l["diagnostics_last"].contains(key)) << key;
  }
  // Every published pose was received.
  const int received = static_cast<int>(l["poses"].size());
  EXPECT_EQ(received, live["poses_published"].get<int>());

  // The checks below need a machine on which the node keeps up at 1x. On one that is
  // overloaded (other jobs; this test runs alone among the suite's tests) the node merges most
  // packets and cannot track: say so instead of failing on the machine's account.
  const int packets = live["packets"].get<int>();
  const int merged = live["merged_packets"].get<int>();
  if (merged > packets / 4) {
    std::ifstream loadavg("/proc/loadavg");
    std::string load;
    std::getline(loadavg, load);
    GTEST_SKIP() << "the node did not keep up at 1x: " << merged << " of " << packets
                 << " packets merged (load average " << load << " on "
                 << std::thread::hardware_concurrency()
                 << " cores); pose-rate, ATE, path, map and pose TF checks need a machine that is "
                    "not overloaded";
  }
  for (const char* topic : {"path", "map"}) EXPECT_GT(c.value(topic, 0), 0) << topic;
  EXPECT_EQ(last.value("odometry", none).value("frame_id", ""), "world");
  EXPECT_EQ(last.value("odometry", none).value("child_frame_id", ""), "body");
  EXPECT_GT(last.value("map", none).value("points", 0), 0);
  EXPECT_GT(l["tf"].value("/tf:world->body", 0), 0);

  // Poses for >= 90 % of the frames after initialisation.
  const int after_init = live["frames_after_init"].get<int>();
  ASSERT_GT(after_init, 0);
  EXPECT_GE(received, 0.9 * after_init) << received << " poses for " << after_init << " frames";

  // ATE of the received poses within the bound `aquaev run` meets on this bag.
  eval::Trajectory est;
  for (const auto& p : l["poses"]) {
    PoseStamped q;
    q.t_ns = p[0].get<TimeNs>();
    q.p_w_b = Eigen::Vector3d(p[1].get<double>(), p[2].get<double>(), p[3].get<double>());
    q.q_w_b = Eigen::Quaterniond(p[7].get<double>(), p[4].get<double>(), p[5].get<double>(),
                                 p[6].get<double>());
    est.push_back(q);
  }
  const auto gt = eval::read_trajectory((data_ / "gt.tum").string());
  const auto ate = eval::compute_ate(gt, est, eval::EvalOptions{});
  const double len = eval::path_length(gt);
  std::printf(
      "live 1x: %d poses received for %d frames after initialisation; ATE rmse %.4f m "
      "(%.2f %% of %.2f m), %d of %d packets merged\n",
      received, after_init, ate.stats.rmse, 100 * ate.stats.rmse / len, len, merged, packets);
  ASSERT_TRUE(s.contains("ate_rmse_m"));
  // Merged frames are farther apart and their timing varies from run to run: the offline bound
  // holds for a node that (nearly) kept up. With merging, the accuracy is measured, not bounded
  // here (docs/ros.md: 1.05-2.89 % over 12 runs); LiveWithoutMergingEqualsTheOfflineRun checks
  // that the live path itself loses nothing.
  if (merged <= packets / 10) {
    EXPECT_LT(ate.stats.rmse, kAteBound * len);
    EXPECT_LT(s["ate_rmse_m"].get<double>(), kAteBound * len);
  }
}

TEST_F(RosNode, LiveWithoutMergingEqualsTheOfflineRun) {
  // The same bag played live (merging off, serial mode) and read offline by `aquaev run`'s
  // run_sequence: the same packets, the same frames, the same trajectory, bit for bit.
  const fs::path config = work_ / "no_merge.yaml";
  std::ofstream(config) << "pipeline:\n  serial: true\n"
                        << "live:\n  max_waiting_packets: 1000000000\n"
                        << "  max_queued_events: 1000000000000\n";
  extra_params_ = {{"config", config.string()}};
  const auto run = run_live(1.0, /*launch=*/false);
  if (!run) return;
  const auto& live = run->first["live"];
  EXPECT_EQ(live["merged_packets"].get<int>(), 0);
  EXPECT_EQ(live["reductions"].get<int>(), 0);

  pipeline::Config c;
  io::load_yaml_file(config.string(), c);
  const StereoRig rig = io::load_kalibr((data_ / "calibration").string(), "", c.calibration);
  auto source = io::open_event_source((data_ / "data.bag").string(), c.input);
  pipeline::RunOptions ro;
  ro.out_dir = (work_ / "offline").string();
  ro.gt_path = (data_ / "gt.tum").string();
  const auto offline = pipeline::run_sequence(*source, rig, c, ro);

  EXPECT_EQ(live["frames"].get<int>(), offline.frames);
  EXPECT_EQ(live["poses_published"].get<int>(), offline.poses);
  const std::string live_traj = slurp(work_ / "out" / "trajectory.tum");
  EXPECT_FALSE(live_traj.empty());
  EXPECT_EQ(live_traj, slurp(work_ / "offline" / "trajectory.tum"));
  ASSERT_TRUE(offline.ate_rmse_m && offline.path_length_m);
  EXPECT_LT(*offline.ate_rmse_m, kAteBound * *offline.path_length_m);
  EXPECT_DOUBLE_EQ(run->first["ate_rmse_m"].get<double>(), *offline.ate_rmse_m);
  std::printf("live without merging: %d frames, %d poses, ATE %.4f m (%.2f %%), as offline\n",
              offline.frames, offline.poses, *offline.ate_rmse_m,
              100 * *offline.ate_rmse_m / *offline.path_length_m);
  check_covariances(run->second);
}

TEST_F(RosNode, FourTimesRealTimeKeepsUpOrMergesAndDropsNothing) {
  const auto run = run_live(4.0, /*launch=*/false);
  if (!run) return;
  const auto& [s, l] = *run;
  const auto& live = s["live"];
  // Kept up (never more than max_waiting_packets = 1 waiting) or merged.
  if (live["max_packets_queued"].get<int>() > 1) {
    EXPECT_GT(live["merged_packets"].get<int>(), 0);
  }
  // Lag is reported in the diagnostics topic as well as in summary.json.
  EXPECT_TRUE(l["diagnostics_max"].contains("lag_ms"));
  EXPECT_TRUE(l["diagnostics_max"].contains("merged_packets"));
  EXPECT_FALSE(live["lag_ms"]["p99"].is_null());
  // Poses are not required here: a machine that cannot keep up merges into frames too far apart
  // to track (docs/ros.md); the figures are printed.
  std::printf("live 4x: max lag on /diagnostics %.1f ms, merged packets %d, poses %d\n",
              l["diagnostics_max"].value("lag_ms", -1.0), live["merged_packets"].get<int>(),
              live["poses_published"].get<int>());
}

TEST_F(RosNode, AnUnknownParameterIsAnError) {
  h::Master master(work_);
  h::Child node({AQUAEV_NODE_PATH, "__name:=aquaev", "_calib:=" + (data_ / "calibration").string(),
                 "_bogus:=3"},
                master.env(), work_ / "node.log");
  const auto code = node.wait_for(std::chrono::seconds(30));
  ASSERT_TRUE(code) << "the node did not exit";
  EXPECT_EQ(*code, 2);
  const std::string log = slurp(work_ / "node.log");
  EXPECT_NE(log.find("unknown parameter ~bogus"), std::string::npos) << log;
}

}  // namespace
}  // namespace aquaev
