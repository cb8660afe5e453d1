#include "aquaev/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <thread>

#include "aquaev/core/error.hpp"

namespace aquaev::sim {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Matrix3d rpy(const std::vector<double>& deg) {
  const double r = deg.size() > 0 ? deg[0] * kDeg : 0.0;
  const double p = deg.size() > 1 ? deg[1] * kDeg : 0.0;
  const double y = deg.size() > 2 ? deg[2] * kDeg : 0.0;
  return (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

std::shared_ptr<const CameraModel> make_camera(const CameraOptions& c) {
  if (c.distortion.size() != 4 && c.distortion.size() != 5 && !c.distortion.empty()) {
    throw ConfigError("rig.*.distortion: expected 4 or 5 radtan coefficients");
  }
  return std::make_shared<PinholeRadtan>(c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.distortion);
}

Eigen::Vector3d vec3(const std::vector<double>& v) {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < std::min<std::size_t>(3, v.size()); ++i)
    r[static_cast<int>(i)] = v[i];
  return r;
}

}  // namespace

ImuSample ideal_imu(const BodyState& s, double gravity, TimeNs t_ns) {
  ImuSample m;
  m.t_ns = t_ns;
  const Eigen::Vector3d g_w(0.0, 0.0, -gravity);
  m.acc = s.R_w_b.transpose() * (s.a_w - g_w);
  m.gyro = s.omega_b;
  return m;
}

StereoRig make_rig(const Scenario& sc) {
  StereoRig rig;
  rig.left = make_camera(sc.rig.left);
  rig.right = make_camera(sc.rig.right);
  // Nominal downward mounting: camera x = -body y, camera y = -body x, camera z = -body z.
  Eigen::Matrix3d R_nom;
  R_nom.col(0) = Eigen::Vector3d(0, -1, 0);
  R_nom.col(1) = Eigen::Vector3d(-1, 0, 0);
  R_nom.col(2) = Eigen::Vector3d(0, 0, -1);
  rig.T_b_cl = Eigen::Isometry3d::Identity();
  rig.T_b_cl.linear() = R_nom * rpy(sc.rig.cl_rpy_deg);
  rig.T_b_cl.translation() = vec3(sc.rig.t_b_cl_m);
  Eigen::Isometry3d T_cl_cr = Eigen::Isometry3d::Identity();
  T_cl_cr.linear() = rpy(sc.rig.right_rpy_deg);
  T_cl_cr.translation() = Eigen::Vector3d(sc.rig.baseline_m, 0.0, 0.0);
  rig.T_cr_cl = T_cl_cr.inverse();
  rig.imu.acc_noise_density = sc.imu.acc_noise_density;
  rig.imu.acc_random_walk = sc.imu.acc_random_walk;
  rig.imu.gyro_noise_density = sc.imu.gyro_noise_density;
  rig.imu.gyro_random_walk = sc.imu.gyro_random_walk;
  rig.imu.update_rate_hz = sc.imu.rate_hz;
  rig.has_imu_noise = true;
  rig.left_topic = sc.output.left_topic;
  rig.right_topic = sc.output.right_topic;
  rig.imu_topic = sc.output.imu_topic;
  return rig;
}

Scenario without_noise(Scenario s) {
  s.events.threshold_mismatch = 0.0;
  s.events.ba_rate_hz = 0.0;
  s.events.hot_pixel_fraction = 0.0;
  s.events.hot_pixels = 0;
  s.imu.acc_noise_density = 0.0;
  s.imu.acc_random_walk = 0.0;
  s.imu.gyro_noise_density = 0.0;
  s.imu.gyro_random_walk = 0.0;
  s.imu.initial_acc_bias = 0.0;
  s.imu.initial_gyro_bias = 0.0;
  return s;
}

Simulator::Simulator(Scenario scenario)
    : scenario_(std::move(scenario)),
      rig_(make_rig(scenario_)),
      scene_(
          std::make_unique<FloorScene>(scenario_.scene, scenario_.water,
                                       derive_seed(static_cast<std::uint64_t>(scenario_.seed), 1))),
      trajectory_(scenario_.motion, derive_seed(static_cast<std::uint64_t>(scenario_.seed), 2),
                  scenario_.duration_s),
      imu_rng_(derive_seed(static_cast<std::uint64_t>(scenario_.seed), 3)) {
  const auto seed = static_cast<std::uint64_t>(scenario_.seed);
  T_b_c_[kLeft] = rig_.T_b_cl;
  T_b_c_[kRight] = rig_.T_b_cr();
  start_ns_ = scenario_.output.start_time_ns;
  n_packets_ = std::max<std::int64_t>(
      1, std::llround(scenario_.duration_s * scenario_.output.event_rate_hz));
  for (int cam = 0; cam < 2; ++cam) {
    renderers_[cam] = std::make_unique<CameraRenderer>(camera(cam));
    event_cams_[cam] =
        std::make_unique<EventCamera>(camera(cam).width(), camera(cam).height(), scenario_.events,
                                      scenario_.water.light_level, derive_seed(seed, 10 + cam));
    render_log_intensity(cam, start_ns_, buffers_[cam]);
    event_cams_[cam]->reset(buffers_[cam], start_ns_);
  }
  bias_acc_ = Eigen::Vector3d(imu_rng_.normal(), imu_rng_.normal(), imu_rng_.normal()) *
              scenario_.imu.initial_acc_bias;
  bias_gyro_ = Eigen::Vector3d(imu_rng_.normal(), imu_rng_.normal(), imu_rng_.normal()) *
               scenario_.imu.initial_gyro_bias;
  k_next_ = 1;
}

Simulator::~Simulator() = default;

TimeNs Simulator::packet_time(std::int64_t k) const {
  return start_ns_ + static_cast<TimeNs>(std::llround(static_cast<double>(k) * 1e9 /
                                                      scenario_.output.event_rate_hz));
}

BodyState Simulator::state_at(TimeNs t) const { return trajectory_.at(seconds(t)); }

PoseStamped Simulator::pose_at(TimeNs t) const {
  const BodyState s = state_at(t);
  PoseStamped p;
  p.t_ns = t;
  p.p_w_b = s.p_w;
  p.q_w_b = Eigen::Quaterniond(s.R_w_b).normalized();
  return p;
}

Eigen::Isometry3d Simulator::T_w_c(int cam, TimeNs t) const {
  const BodyState s = state_at(t);
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
  T_w_b.linear() = s.R_w_b;
  T_w_b.translation() = s.p_w;
  return T_w_b * T_b_c_[cam];
}

std::optional<Eigen::Vector3d> Simulator::floor_point(int cam, TimeNs t,
                                                      const Eigen::Vector2d& uv) const {
  Eigen::Vector2d xn;
  if (!camera(cam).undistort(uv, xn)) return std::nullopt;
  const Eigen::Isometry3d T = T_w_c(cam, t);
  const Eigen::Vector3d r = T.linear() * Eigen::Vector3d(xn.x(), xn.y(), 1.0);
  const double lambda = intersect_floor(*scene_, T.translation(), r);
  if (lambda <= 0) return std::nullopt;
  return Eigen::Vector3d(T.translation() + lambda * r);
}

std::optional<double> Simulator::depth_at(int cam, TimeNs t, const Eigen::Vector2d& uv) const {
  const auto p = floor_point(cam, t, uv);
  if (!p) return std::nullopt;
  return (T_w_c(cam, t).inverse() * *p).z();
}

void Simulator::render_log_intensity(int cam, TimeNs t, std::vector<float>& out,
                                     std::vector<float>* depth) const {
  renderers_[cam]->render(*scene_, scenario_.water, T_w_c(cam, t), seconds(t), out, depth);
}

std::vector<std::uint8_t> Simulator::render_image(int cam, TimeNs t) const {
  std::vector<float> L;
  render_log_intensity(cam, t, L);
  std::vector<std::uint8_t> img(L.size());
  const double white = scenario_.water.light_level + scenario_.water.dark_level;
  for (std::size_t i = 0; i < L.size(); ++i) {
    const double v =
        std::pow(std::clamp(std::exp(static_cast<double>(L[i])) / white, 0.0, 1.0), 1.0 / 2.2);
    img[i] = static_cast<std::uint8_t>(std::lround(255.0 * v));
  }
  return img;
}

TimeNs Simulator::render_interval(TimeNs t) const {
  const auto& ev = scenario_.events;
  const BodyState s = state_at(t);
  // Largest image speed [px/s] of the floor points seen at a 5 x 5 grid of pixels of each camera
  // (the flow of a plane is smooth, so the grid maximum times a 25 % margin bounds it), plus the
  // caustics' drift seen at the nearest depth.
  double flow = 0;
  for (int cam = 0; cam < 2; ++cam) {
    const Eigen::Isometry3d T = T_w_c(cam, t);
    const Eigen::Matrix3d R_c_w = T.linear().transpose();
    const Eigen::Matrix3d R_c_b = T_b_c_[cam].linear().transpose();
    // Camera velocity and angular rate in the camera frame.
    const Eigen::Vector3d v_c =
        R_c_w * (s.v_w + s.R_w_b * s.omega_b.cross(T_b_c_[cam].translation()));
    const Eigen::Vector3d w_c = R_c_b * s.omega_b;
    const auto& cm = camera(cam);
    for (int j = 0; j < 5; ++j) {
      for (int i = 0; i < 5; ++i) {
        const Eigen::Vector2d uv(i * (cm.width() - 1) / 4.0, j * (cm.height() - 1) / 4.0);
        Eigen::Vector2d xn;
        if (!cm.undistort(uv, xn)) continue;
        const Eigen::Vector3d r = T.linear() * Eigen::Vector3d(xn.x(), xn.y(), 1.0);
        double lambda = intersect_floor(*scene_, T.translation(), r);
        if (lambda <= 0) lambda = 0.05;  // above the horizon: bound as a very near point
        const double z = std::max(lambda - scene_->relief_amplitude(), 0.05);
        const Eigen::Vector3d p_c(xn.x() * z, xn.y() * z, z);
        const Eigen::Vector3d dp = -w_c.cross(p_c) - v_c;  // a static point seen from the camera
        const double du = cm.fx() * (dp.x() * z - p_c.x() * dp.z()) / (z * z);
        const double dv = cm.fy() * (dp.y() * z - p_c.y() * dp.z()) / (z * z);
        double pix = std::hypot(du, dv);
        if (scene_->has_caustics()) {
          pix += std::max(cm.fx(), cm.fy()) * scenario_.water.caustic_speed_mps *
                 std::sqrt(1.0 + xn.squaredNorm()) / z;
        }
        flow = std::max(flow, 1.25 * pix);
      }
    }
  }
  double dt = ev.max_render_interval_ms * 1e-3;
  if (flow > 0) dt = std::min(dt, ev.max_pixel_motion_px / flow);
  dt = std::max(dt, ev.min_render_interval_us * 1e-6);
  return std::max<TimeNs>(1, static_cast<TimeNs>(std::llround(dt * 1e9)));
}

void Simulator::simulate_camera(int cam, const std::vector<TimeNs>& renders, TimeNs t0, TimeNs t1,
                                EventArray& out) {
  auto& ec = *event_cams_[cam];
  auto& buf = buffers_[cam];
  for (TimeNs t : renders) {
    render_log_intensity(cam, t, buf);
    ec.step(buf, t, out);
  }
  ec.add_noise(t0, t1, out);
  sort_events(out);
}

ImuSample Simulator::next_imu_sample() {
  const auto& o = scenario_.imu;
  const TimeNs t =
      start_ns_ + static_cast<TimeNs>(std::llround(static_cast<double>(imu_k_) * 1e9 / o.rate_hz));
  ++imu_k_;
  ImuSample m = ideal_imu(state_at(t), o.gravity, t);
  // Discrete white noise sigma_d = sigma_c sqrt(rate); bias random walk sigma_c sqrt(dt) per step.
  const double sa = o.acc_noise_density * std::sqrt(o.rate_hz);
  const double sg = o.gyro_noise_density * std::sqrt(o.rate_hz);
  const Eigen::Vector3d na(imu_rng_.normal(), imu_rng_.normal(), imu_rng_.normal());
  const Eigen::Vector3d ng(imu_rng_.normal(), imu_rng_.normal(), imu_rng_.normal());
  m.acc += bias_acc_ + sa * na;
  m.gyro += bias_gyro_ + sg * ng;
  if (record_biases_) biases_.push_back(ImuBias{t, bias_acc_, bias_gyro_});
  const double sq_dt = std::sqrt(1.0 / o.rate_hz);
  const Eigen::Vector3d wa(imu_rng_.normal(), imu_rng_.normal(), imu_rng_.normal());
  const Eigen::Vector3d wg(imu_rng_.normal(), imu_rng_.normal(), imu_rng_.normal());
  bias_acc_ += o.acc_random_walk * sq_dt * wa;
  bias_gyro_ += o.gyro_random_walk * sq_dt * wg;
  return m;
}

std::optional<StereoEventPacket> Simulator::next_packet() {
  if (done()) return std::nullopt;
  const TimeNs t0 = packet_time(k_next_ - 1), t1 = packet_time(k_next_);
  StereoEventPacket pkt;
  pkt.t_ref_ns = t1;
  // Render instants in (t0, t1], shared by both cameras.
  std::vector<TimeNs> renders;
  for (TimeNs t = t0; t < t1;) {
    t = std::min(t1, t + render_interval(t));
    renders.push_back(t);
  }
  if (scenario_.threads >= 2) {
    std::thread right([&] { simulate_camera(kRight, renders, t0, t1, pkt.right); });
    simulate_camera(kLeft, renders, t0, t1, pkt.left);
    right.join();
  } else {
    simulate_camera(kLeft, renders, t0, t1, pkt.left);
    simulate_camera(kRight, renders, t0, t1, pkt.right);
  }
  const double imu_period_ns = 1e9 / scenario_.imu.rate_hz;
  while (start_ns_ +
             static_cast<TimeNs>(std::llround(static_cast<double>(imu_k_) * imu_period_ns)) <=
         t1) {
    pkt.imu.push_back(next_imu_sample());
  }
  const double gt_period_ns = 1e9 / scenario_.output.gt_rate_hz;
  for (;;) {
    const TimeNs t =
        start_ns_ + static_cast<TimeNs>(std::llround(static_cast<double>(gt_k_) * gt_period_ns));
    if (t > t1) break;
    pkt.ground_truth.push_back(pose_at(t));
    ++gt_k_;
  }
  ++k_next_;
  stats_.packets++;
  stats_.renders += renders.size();
  stats_.events[kLeft] += pkt.left.size();
  stats_.events[kRight] += pkt.right.size();
  stats_.imu_samples += pkt.imu.size();
  stats_.poses += pkt.ground_truth.size();
  return pkt;
}

}  // namespace aquaev::sim
