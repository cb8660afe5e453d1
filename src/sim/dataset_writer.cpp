#include "aquaev/sim/dataset_writer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <numbers>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aquaev/core/error.hpp"
#include "aquaev/core/params.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/io/yaml_params.hpp"

namespace fs = std::filesystem;

namespace aquaev::sim {

namespace {

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

/// Per-camera state of the preview renderer: last timestamp per pixel and recent events.
struct PreviewCamera {
  int width = 0, height = 0;
  std::vector<TimeNs> last;
  std::vector<std::int8_t> last_pol;
  std::deque<Event> recent;
};

void update_preview(PreviewCamera& pc, const EventArray& events, TimeNs t_ref, TimeNs window) {
  for (const auto& e : events) {
    const std::size_t i = static_cast<std::size_t>(e.y) * pc.width + e.x;
    pc.last[i] = e.t_ns;
    pc.last_pol[i] = e.polarity ? 1 : -1;
    pc.recent.push_back(e);
  }
  while (!pc.recent.empty() && pc.recent.front().t_ns <= t_ref - window) pc.recent.pop_front();
}

/// Three panels side by side: clean image, accumulated events (ON red, OFF blue), time surface.
cv::Mat preview_panels(const Simulator& sim, int cam, const PreviewCamera& pc, TimeNs t_ref,
                       double tau_ms) {
  const int w = pc.width, h = pc.height;
  cv::Mat out(h, 3 * w + 8, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto img = sim.render_image(cam, t_ref);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::uint8_t g = img[static_cast<std::size_t>(y) * w + x];
      out.at<cv::Vec3b>(y, x) = cv::Vec3b(g, g, g);
    }
  }
  std::vector<int> count(static_cast<std::size_t>(w) * h, 0);
  for (const auto& e : pc.recent)
    count[static_cast<std::size_t>(e.y) * w + e.x] += e.polarity ? 1 : -1;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int c = count[static_cast<std::size_t>(y) * w + x];
      const int s = std::min(255, 90 * std::abs(c));
      cv::Vec3b px(255, 255, 255);
      if (c > 0)
        px = cv::Vec3b(static_cast<std::uint8_t>(255 - s), static_cast<std::uint8_t>(255 - s), 255);
      if (c < 0)
        px = cv::Vec3b(255, static_cast<std::uint8_t>(255 - s), static_cast<std::uint8_t>(255 - s));
      out.at<cv::Vec3b>(y, w + 4 + x) = px;
      // Time surface (paper Eq. 1): exp(-(t_ref - t_last) / tau).
      const TimeNs tl = pc.last[static_cast<std::size_t>(y) * w + x];
      const double ts = tl > 0 ? std::exp(-static_cast<double>(t_ref - tl) * 1e-6 / tau_ms) : 0.0;
      const auto g = static_cast<std::uint8_t>(std::lround(255.0 * ts));
      out.at<cv::Vec3b>(y, 2 * w + 8 + x) = cv::Vec3b(g, g, g);
    }
  }
  return out;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  if (!f) throw InputError(fmt::format("cannot write {}", p.string()));
  f << text;
  if (!f) throw InputError(fmt::format("cannot write {}", p.string()));
}

}  // namespace

fs::path scenario_directory() {
  if (const char* env = std::getenv("AQUAEV_SCENARIO_DIR"); env && *env) return env;
  std::vector<fs::path> candidates;
#ifdef AQUAEV_SOURCE_DIR
  candidates.emplace_back(fs::path(AQUAEV_SOURCE_DIR) / "config" / "scenarios");
#endif
  const fs::path exe = executable_dir();
  if (!exe.empty()) candidates.push_back(exe.parent_path() / "share" / "aquaev" / "scenarios");
  for (const auto& c : candidates) {
    std::error_code ec;
    if (fs::is_directory(c, ec)) return c;
  }
  return {};
}

std::vector<std::string> list_scenarios() {
  std::vector<std::string> names;
  const fs::path dir = scenario_directory();
  if (dir.empty()) return names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().extension() != ".yaml") continue;
    fs::path rel = fs::relative(e.path(), dir);
    rel.replace_extension();
    names.push_back(rel.generic_string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

Scenario load_scenario(const std::string& name_or_file) {
  fs::path path(name_or_file);
  std::error_code ec;
  if (!(path.extension() == ".yaml" || path.extension() == ".yml") ||
      !fs::is_regular_file(path, ec)) {
    const fs::path dir = scenario_directory();
    const fs::path candidate = dir / (name_or_file + ".yaml");
    if (dir.empty() || !fs::is_regular_file(candidate, ec)) {
      if (path.extension() == ".yaml" || path.extension() == ".yml") {
        throw InputError(fmt::format("scenario file {} does not exist", name_or_file));
      }
      const auto names = list_scenarios();
      throw InputError(fmt::format(
          "unknown scenario '{}'; available: {}", name_or_file,
          names.empty() ? std::string("(none found)") : fmt::format("{}", fmt::join(names, ", "))));
    }
    path = candidate;
  }
  Scenario s;
  s.name.clear();
  io::load_yaml_file(path.string(), s);
  if (s.name.empty()) s.name = path.stem().string();
  return s;
}

std::string tum_line(const PoseStamped& p) {
  const TimeNs sec = p.t_ns / 1'000'000'000, nsec = p.t_ns % 1'000'000'000;
  const Eigen::Quaterniond q = p.q_w_b.normalized();
  return fmt::format("{}.{:09d} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", sec, nsec,
                     p.p_w_b.x(), p.p_w_b.y(), p.p_w_b.z(), q.x(), q.y(), q.z(), q.w());
}

DatasetInfo write_dataset(Simulator& sim, const fs::path& out_dir, const WriteOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  const Scenario& sc = sim.scenario();
  std::error_code ec;
  fs::create_directories(out_dir / "calibration", ec);
  if (ec) throw InputError(fmt::format("cannot create {}: {}", out_dir.string(), ec.message()));

  // Calibration and the effective scenario first (cheap, and useful even if the run is stopped).
  io::write_kalibr_camchain((out_dir / "calibration" / "camchain-imucam.yaml").string(), sim.rig());
  io::write_kalibr_imu((out_dir / "calibration" / "imu.yaml").string(), sim.rig().imu,
                       sc.output.imu_topic);
  {
    std::ostringstream s;
    params::print_yaml(s, sc);
    write_text(out_dir / "scenario.yaml", s.str());
  }

  std::unique_ptr<io::BagWriter> bag;
  if (options.write_bag && io::bag_support_available()) {
    bag = std::make_unique<io::BagWriter>((out_dir / "data.bag").string());
  }
  std::ofstream tum(out_dir / "gt.tum");
  if (!tum) throw InputError(fmt::format("cannot write {}", (out_dir / "gt.tum").string()));

  std::array<PreviewCamera, 2> preview;
  std::vector<TimeNs> preview_at;
  for (double t : options.preview_times_s) preview_at.push_back(sim.start_ns() + from_seconds(t));
  std::sort(preview_at.begin(), preview_at.end());
  std::size_t next_preview = 0;
  if (!preview_at.empty()) {
    fs::create_directories(out_dir / "preview", ec);
    for (int cam = 0; cam < 2; ++cam) {
      preview[cam].width = sim.camera(cam).width();
      preview[cam].height = sim.camera(cam).height();
      preview[cam].last.assign(static_cast<std::size_t>(preview[cam].width) * preview[cam].height,
                               0);
      preview[cam].last_pol.assign(preview[cam].last.size(), 0);
    }
  }

  DatasetInfo info;
  info.scenario = sc.name;
  info.difficulty = sc.difficulty;
  info.seed = sc.seed;
  info.duration_s = to_seconds(sim.end_ns() - sim.start_ns());
  std::optional<Eigen::Vector3d> prev_p;
  double speed_sum = 0;
  std::uint64_t speed_n = 0;
  const TimeNs window = from_ms(options.preview_window_ms);
  while (auto pkt = sim.next_packet()) {
    if (bag) {
      bag->write_events(sc.output.left_topic, pkt->t_ref_ns, pkt->left, sim.camera(kLeft).width(),
                        sim.camera(kLeft).height());
      bag->write_events(sc.output.right_topic, pkt->t_ref_ns, pkt->right,
                        sim.camera(kRight).width(), sim.camera(kRight).height());
      for (const auto& m : pkt->imu) bag->write_imu(sc.output.imu_topic, m);
      for (const auto& p : pkt->ground_truth) bag->write_pose(sc.output.gt_topic, p, "world");
    }
    for (const auto& p : pkt->ground_truth) {
      tum << tum_line(p);
      if (prev_p) info.path_length_m += (p.p_w_b - *prev_p).norm();
      prev_p = p.p_w_b;
      const BodyState s = sim.state_at(p.t_ns);
      info.max_speed_mps = std::max(info.max_speed_mps, s.v_w.norm());
      info.max_angular_rate_dps =
          std::max(info.max_angular_rate_dps, s.omega_b.norm() * 180.0 / std::numbers::pi);
      speed_sum += s.v_w.norm();
      ++speed_n;
    }
    if (!preview_at.empty()) {
      update_preview(preview[kLeft], pkt->left, pkt->t_ref_ns, window);
      update_preview(preview[kRight], pkt->right, pkt->t_ref_ns, window);
      while (next_preview < preview_at.size() && pkt->t_ref_ns >= preview_at[next_preview]) {
        const cv::Mat l =
            preview_panels(sim, kLeft, preview[kLeft], pkt->t_ref_ns, options.preview_tau_ms);
        const cv::Mat r =
            preview_panels(sim, kRight, preview[kRight], pkt->t_ref_ns, options.preview_tau_ms);
        cv::Mat both;
        cv::vconcat(l, cv::Mat(4, l.cols, CV_8UC3, cv::Scalar(255, 255, 255)), both);
        cv::vconcat(both, r, both);
        const auto name =
            fmt::format("preview_{:07.3f}s.png", to_seconds(pkt->t_ref_ns - sim.start_ns()));
        cv::imwrite((out_dir / "preview" / name).string(), both);
        ++next_preview;
      }
    }
    if (options.progress)
      options.progress(static_cast<std::int64_t>(sim.stats().packets), sim.packet_count());
  }
  if (bag) bag->close();
  tum.close();
  const SimStats& st = sim.stats();
  info.events_left = st.events[kLeft];
  info.events_right = st.events[kRight];
  info.imu_samples = st.imu_samples;
  info.poses = st.poses;
  info.packets = st.packets;
  info.renders = st.renders;
  info.bag_written = static_cast<bool>(bag);
  info.mean_speed_mps = speed_n ? speed_sum / static_cast<double>(speed_n) : 0.0;
  info.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  nlohmann::ordered_json j;
  j["scenario"] = info.scenario;
  j["description"] = sc.description;
  j["difficulty"] = info.difficulty;
  j["seed"] = info.seed;
  j["duration_s"] = info.duration_s;
  j["start_time_ns"] = sim.start_ns();
  j["path_length_m"] = info.path_length_m;
  j["mean_speed_mps"] = info.mean_speed_mps;
  j["max_speed_mps"] = info.max_speed_mps;
  j["max_angular_rate_dps"] = info.max_angular_rate_dps;
  // Where the robot stands still (start hover and full stops, seconds from the start; the ramps
  // of stop_ramp_s before and after each are decelerating / accelerating).
  j["start_hover_s"] = sim.trajectory().start_hover_s();
  j["stop_ramp_s"] = sim.trajectory().ramp_s();
  nlohmann::ordered_json stops = nlohmann::ordered_json::array();
  for (const auto& stop : sim.trajectory().stops()) stops.push_back({stop.t_stop, stop.t_go});
  j["stops_s"] = stops;
  j["hot_pixels"] = {sim.event_camera(kLeft).hot_pixels().size(),
                     sim.event_camera(kRight).hot_pixels().size()};
  j["ba_rate_per_pixel_hz"] = sim.event_camera(kLeft).ba_rate_hz();
  j["events"] = {{"left", info.events_left}, {"right", info.events_right}};
  j["events_per_camera"] = {info.events_left, info.events_right};
  j["event_rate_per_camera_hz"] =
      info.duration_s > 0
          ? 0.5 * static_cast<double>(info.events_left + info.events_right) / info.duration_s
          : 0.0;
  j["event_messages_per_camera"] = info.packets;
  j["imu_samples"] = info.imu_samples;
  j["gt_poses"] = info.poses;
  j["renders"] = info.renders;
  j["topics"] = {{"left_events", sc.output.left_topic},
                 {"right_events", sc.output.right_topic},
                 {"imu", sc.output.imu_topic},
                 {"ground_truth", sc.output.gt_topic}};
  j["files"] = {{"bag", info.bag_written ? "data.bag" : ""},
                {"ground_truth", "gt.tum"},
                {"calibration", "calibration/camchain-imucam.yaml"},
                {"imu_calibration", "calibration/imu.yaml"},
                {"scenario", "scenario.yaml"}};
  j["sensor"] = {{"width", sim.camera(kLeft).width()},
                 {"height", sim.camera(kLeft).height()},
                 {"baseline_m", sim.rig().baseline()}};
  j["wall_time_s"] = info.wall_time_s;
  write_text(out_dir / "info.json", j.dump(2) + "\n");
  return info;
}

}  // namespace aquaev::sim
