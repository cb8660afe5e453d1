#include "aquaev/pipeline/live_session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "aquaev/backend/so3.hpp"
#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/live.hpp"
#include "aquaev/pipeline/odometry.hpp"
#include "aquaev/pipeline/run.hpp"
#include "aquaev/viz/tracks.hpp"

namespace aquaev::pipeline {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.3f}", v) : "n/a"; }

LiveState to_live(backend::TrackingState s) {
  switch (s) {
    case backend::TrackingState::kTracking:
      return LiveState::kTracking;
    case backend::TrackingState::kLost:
      return LiveState::kLost;
    case backend::TrackingState::kInitializing:
      break;
  }
  return LiveState::kInitializing;
}

Config load_config(const LiveSettings& s) {
  Config c;
  if (!s.config.empty()) io::load_yaml_file(s.config, c);
  if (s.no_imu) c.backend.use_imu = false;
  if (s.serial) c.pipeline.serial = true;
  if (!s.left_topic.empty()) c.input.left_topic = s.left_topic;
  if (!s.right_topic.empty()) c.input.right_topic = s.right_topic == "none" ? "" : s.right_topic;
  if (!s.imu_topic.empty()) c.input.imu_topic = s.imu_topic;
  if (c.input.left_topic.empty())
    throw InputError("no left event topic: set ~left_topic (input.left_topic is empty)");
  if (c.backend.use_imu && c.input.imu_topic.empty())
    throw InputError("no IMU topic: set ~imu_topic, or ~no_imu to run on stereo events only");
  if (c.live.solve_budget_periods > 0.0 && c.input.packet_rate_hz > 0.0) {
    c.backend.solver.max_solve_time_s = std::min(
        c.backend.solver.max_solve_time_s, c.live.solve_budget_periods / c.input.packet_rate_hz);
  }
  return c;
}

/// The input options with the live lookahead (live_options.hpp).
/// The odometry message's covariances from the estimator's (docs/ros.md). Pose: the estimator's
/// [p_w, θ_w] block as it is. Twist in the body frame: v_b = R_w_bᵀ v_w, so with R_true =
/// Exp(dθ_w) R_w_b its error is R_w_bᵀ [v_w]x dθ_w + R_w_bᵀ dv_w; omega_b = gyro - b_g, whose error
/// is -db_g plus the white noise of one gyro sample (density^2 x rate).
void set_covariances(const backend::FrameResult& b, const ImuNoise& imu, double noise_scale,
                     LiveFrame& frame) {
  frame.has_pose_covariance = frame.has_pose && b.covariance_dim >= 6;
  if (frame.has_pose_covariance) frame.pose_covariance = b.covariance.topLeftCorner<6, 6>();
  frame.has_twist_covariance =
      frame.has_pose_covariance && frame.has_velocity && frame.has_rate && b.covariance_dim >= 15;
  if (!frame.has_twist_covariance) return;
  const Eigen::Matrix3d Rt = b.T_w_b.linear().transpose();
  Eigen::Matrix<double, 6, 15> G = Eigen::Matrix<double, 6, 15>::Zero();
  G.block<3, 3>(0, 3) = Rt * backend::so3::skew(b.v_w);
  G.block<3, 3>(0, 6) = Rt;
  G.block<3, 3>(3, 12) = -Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 6, 6> C = G * b.covariance * G.transpose();
  const double sigma = imu.gyro_noise_density * noise_scale;
  C.bottomRightCorner<3, 3>().diagonal().array() += sigma * sigma * imu.update_rate_hz;
  frame.twist_covariance = 0.5 * (C + C.transpose());
}

io::SourceOptions live_input_options(const Config& c) {
  io::SourceOptions o = c.input;
  o.max_lookahead_ms = c.live.max_lookahead_ms;
  return o;
}

}  // namespace

struct LiveSession::Impl {
  Impl(const LiveSettings& s)
      : config(load_config(s)),
        rig(io::load_kalibr(s.calib, "", config.calibration)),
        setup(make_setup()),
        queue(config.live, rig.left->width(), rig.left->height(),
              rig.right ? rig.right->width() : 0, rig.right ? rig.right->height() : 0),
        input(live_input_options(config), setup.has_right, setup.has_imu, queue),
        odometry(config, rig) {
    if (!s.out.empty()) {
      recorder.emplace(s.out, s.gt,
                       std::vector<std::string>{"lag_ms", "latency_ms", "merged_packets",
                                                "reduced_events", "queued_packets"});
    }
  }

  LiveSetup make_setup() const {
    LiveSetup u;
    u.has_right = rig.right != nullptr && !config.input.right_topic.empty();
    u.has_imu = config.backend.use_imu;
    u.left_topic = config.input.left_topic;
    u.right_topic = u.has_right ? config.input.right_topic : "";
    u.imu_topic = u.has_imu ? config.input.imu_topic : "";
    u.T_b_cl = rig.T_b_cl;
    u.T_b_cr = rig.T_b_cr();
    u.width = rig.left->width();
    u.height = rig.left->height();
    return u;
  }

  Config config;
  StereoRig rig;
  LiveSetup setup;
  LiveQueue queue;
  LiveInput input;
  Odometry odometry;
  std::optional<RunRecorder> recorder;
  // The frame between next() and frame_done().
  std::optional<LivePacket> current;
  FrameOutput current_out;
  double current_processing_s = 0.0;
  double current_lag_ms = 0.0;
  SampleStats latency_ms, lag_ms;
  std::uint64_t frames_after_init = 0, poses_published = 0, frames_at_end = 0;
  double last_latency_ms = kNaN;  ///< of the last frame (NaN without a pose)
};

LiveSession::LiveSession(const LiveSettings& settings) : impl_(std::make_unique<Impl>(settings)) {}

LiveSession::~LiveSession() = default;

const LiveSetup& LiveSession::setup() const { return impl_->setup; }

void LiveSession::on_message(LiveRole role, const std::string& type, const std::string& md5,
                             const std::uint8_t* data, std::size_t size, std::int64_t arrival_ns) {
  impl_->input.on_message(static_cast<io::StreamRole>(role), type, md5,
                          std::span<const std::uint8_t>(data, size), arrival_ns);
}

void LiveSession::finish_input(std::int64_t now_ns) { impl_->input.finish(now_ns); }

bool LiveSession::next(int timeout_ms, LiveFrame& frame) {
  Impl& m = *impl_;
  auto lp = m.queue.pop(std::chrono::milliseconds(timeout_ms));
  if (!lp) return false;
  const std::int64_t start = steady_ns();
  m.current_lag_ms = to_ms(start - lp->arrival_ns);
  m.current_out = m.odometry.process(lp->packet);
  m.current_processing_s = to_seconds(steady_ns() - start);
  m.current = std::move(lp);

  const FrameOutput& f = m.current_out;
  const auto& b = f.backend;
  frame = LiveFrame{};
  frame.t_ns = f.t_ns;
  frame.tracked = f.tracked;
  frame.has_pose = f.tracked && b.pose_valid;
  frame.T_w_b = b.T_w_b;
  frame.has_velocity = frame.has_pose && m.config.backend.use_imu;
  if (frame.has_velocity) frame.v_b = b.T_w_b.linear().transpose() * b.v_w;
  if (!m.current->packet.imu.empty()) {
    frame.has_rate = true;
    frame.omega_b = m.current->packet.imu.back().gyro - b.bg;
  }
  set_covariances(b, m.rig.imu, m.config.backend.imu.noise_scale, frame);
  frame.state = to_live(b.state);
  frame.state_name = backend::to_string(b.state);
  frame.tau_stage = f.tau_stage;
  frame.tau_ms = f.tau_ms;
  frame.metric = f.metric;
  frame.features = f.features;
  frame.stereo_matches = f.stereo_matches;
  frame.tracked_landmarks = b.tracked_landmarks;
  frame.lag_ms = m.current_lag_ms;
  frame.merged = m.current->merged;
  frame.reduced_events = m.current->reduced_events;
  return true;
}

void LiveSession::frame_done(std::int64_t publish_ns) {
  Impl& m = *impl_;
  if (!m.current) throw std::logic_error("LiveSession::frame_done without next()");
  double latency = kNaN;
  if (publish_ns != 0) {
    latency = to_ms(publish_ns - m.current->arrival_ns);
    ++m.poses_published;
  }
  m.last_latency_ms = latency;
  // Frames cut at the end of the input waited for data that never came: counted apart.
  if (m.current->at_end) {
    ++m.frames_at_end;
  } else {
    m.lag_ms.add(m.current_lag_ms);
    if (publish_ns != 0) m.latency_ms.add(latency);
  }
  const bool has_pose = m.current_out.tracked && m.current_out.backend.pose_valid;
  // Tracked frames only: the packets the frame rate skips (pipeline.frame_min_flow_px) are none.
  if (m.current_out.tracked && (has_pose || m.frames_after_init > 0)) ++m.frames_after_init;
  if (m.recorder) {
    const double extra[] = {m.current_lag_ms, latency, static_cast<double>(m.current->merged),
                            static_cast<double>(m.current->reduced_events),
                            static_cast<double>(m.queue.stats().packets_queued)};
    m.recorder->add(m.current_out, m.current_processing_s, extra);
  }
  m.current.reset();
}

bool LiveSession::done() const { return impl_->queue.closed_and_empty() && !impl_->current; }

const cv::Mat& LiveSession::time_surface_left() const {
  return impl_->odometry.time_surface_left();
}

const cv::Mat& LiveSession::time_surface_right() const {
  return impl_->odometry.time_surface_right();
}

cv::Mat LiveSession::track_image(const LiveFrame& frame) const {
  const auto& tr = impl_->odometry.last_tracks();
  const std::string label =
      fmt::format("{} features, {} stereo, tau {:.1f} ms, {}", tr.features.size(),
                  tr.stereo_count(), frame.tau_ms, frame.state_name);
  const cv::Mat& l = impl_->odometry.time_surface_left();
  if (l.empty()) return {};
  return viz::draw_stereo_tracks(l, impl_->setup.has_right ? time_surface_right() : cv::Mat(), tr,
                                 cv::Scalar(80, 255, 80), label);
}

std::vector<LiveMapPoint> LiveSession::map_points() const {
  std::vector<LiveMapPoint> out;
  for (const auto& p : impl_->odometry.map_points()) {
    LiveMapPoint q;
    q.x = static_cast<float>(p.p_w.x());
    q.y = static_cast<float>(p.p_w.y());
    q.z = static_cast<float>(p.p_w.z());
    q.observations = static_cast<std::uint32_t>(std::max(p.observations, 0));
    out.push_back(q);
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> LiveSession::diagnostics(
    const LiveFrame& f) const {
  const Impl& m = *impl_;
  const auto q = m.queue.stats();
  const auto in = m.input.stats();
  return {
      {"state", f.state_name},
      {"tau_ms", num(f.tau_ms)},
      {"tau_stage", f.tau_stage},
      {"metric", num(f.metric)},
      {"features", std::to_string(f.features)},
      {"stereo_matches", std::to_string(f.stereo_matches)},
      {"tracked_landmarks", std::to_string(f.tracked_landmarks)},
      {"lag_ms", num(f.lag_ms)},
      {"latency_ms", num(m.last_latency_ms)},
      {"latency_p50_ms", num(m.latency_ms.quantile(0.5))},
      {"latency_p99_ms", num(m.latency_ms.quantile(0.99))},
      {"queued_packets", std::to_string(q.packets_queued)},
      {"merged_packets", std::to_string(q.merged_packets)},
      {"merged_frames", std::to_string(q.merged_frames)},
      {"reductions", std::to_string(q.reductions)},
      {"events_received", std::to_string(in.events_received)},
      {"events_processed", std::to_string(q.events_out)},
      {"events_reduced", std::to_string(q.events_reduced)},
      {"events_dropped_late", std::to_string(in.packetizer.dropped_late_events)},
      {"lost_messages", std::to_string(in.lost_messages)},
      {"frames", std::to_string(q.frames_out)},
      {"poses", std::to_string(m.poses_published)},
  };
}

std::string LiveSession::input_warning() const {
  const auto in = impl_->input.stats();
  const LiveSetup& u = impl_->setup;
  constexpr std::uint64_t kLeftMessages = 10;  // long enough that the others should have come
  if (in.messages[0] < kLeftMessages) return "";
  std::string w;
  if (u.has_right && in.messages[1] == 0)
    w += fmt::format("no message on the right event topic {} after {} left messages", u.right_topic,
                     in.messages[0]);
  if (u.has_imu && in.messages[2] == 0) {
    w += fmt::format("{}no message on the IMU topic {} after {} left messages",
                     w.empty() ? "" : "; ", u.imu_topic, in.messages[0]);
  }
  if (!w.empty()) {
    w += fmt::format(
        ": every packet waits for live.max_lookahead_ms ({} ms of data); check the "
        "topic names, or set ~no_imu / ~right_topic none",
        impl_->config.live.max_lookahead_ms);
  }
  return w;
}

std::string LiveSession::finish() {
  Impl& m = *impl_;
  const auto q = m.queue.stats();
  const auto in = m.input.stats();
  const auto received = static_cast<std::int64_t>(in.events_received);
  const auto accounted = static_cast<std::int64_t>(
      q.events_out + q.events_reduced + q.events_queued + in.packetizer.dropped_late_events);
  const nlohmann::json live{
      {"events_received", in.events_received},
      {"events_processed", q.events_out},
      {"events_reduced", q.events_reduced},
      {"events_queued", q.events_queued},
      {"events_dropped_late", in.packetizer.dropped_late_events},
      {"events_dropped_out_of_bounds", in.packetizer.dropped_out_of_bounds},
      {"events_unaccounted", received - accounted},
      {"lost_messages", in.lost_messages},
      {"messages", {{"left", in.messages[0]}, {"right", in.messages[1]}, {"imu", in.messages[2]}}},
      {"imu_samples_processed", q.imu_out},
      {"packets", in.packets_cut},
      {"frames", q.frames_out},
      {"merged_frames", q.merged_frames},
      {"merged_packets", q.merged_packets},
      {"reductions", q.reductions},
      {"max_packets_queued", q.max_packets_queued},
      {"max_events_queued", q.max_events_queued},
      {"lag_ms", m.lag_ms.to_json()},
      {"latency_ms", m.latency_ms.to_json()},
      {"frames_at_end", m.frames_at_end},
      {"frames_after_init", m.frames_after_init},
      {"poses_published", m.poses_published},
  };
  if (m.recorder) m.recorder->finish(m.odometry, nlohmann::json{{"live", live}});
  return live.dump();
}

}  // namespace aquaev::pipeline
