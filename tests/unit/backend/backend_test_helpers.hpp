#pragma once
/// \file Shared helpers of the back-end tests: a stereo rig and a smooth known trajectory with
/// exact IMU samples.

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/backend/so3.hpp"
#include "aquaev/core/camera.hpp"
#include "aquaev/core/frame_tracks.hpp"
#include "aquaev/core/types.hpp"

namespace aquaev::backend::test {

/// A downward-looking-capable stereo rig: 346x260 px, f = 260 px, 12 cm baseline, a small
/// left-camera-to-body offset.
inline StereoRig make_rig() {
  StereoRig rig;
  rig.left = std::make_shared<PinholeRadtan>(346, 260, 260.0, 260.0, 173.0, 130.0,
                                             std::vector<double>{-0.05, 0.01, 0.0, 0.0});
  rig.right = std::make_shared<PinholeRadtan>(346, 260, 262.0, 261.0, 170.0, 131.0,
                                              std::vector<double>{-0.04, 0.008, 0.0, 0.0});
  rig.T_cr_cl = Eigen::Isometry3d::Identity();
  rig.T_cr_cl.linear() = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.T_cr_cl.translation() = Eigen::Vector3d(-0.12, 0.001, 0.0);
  rig.T_b_cl = Eigen::Isometry3d::Identity();
  rig.T_b_cl.translation() = Eigen::Vector3d(0.03, -0.01, 0.02);
  return rig;
}

/// A smooth trajectory: body position p(t), orientation R(t) = Rz(yaw) Ry(pitch) Rx(roll), with
/// analytic velocity, acceleration and body angular rate.
struct Trajectory {
  Eigen::Vector3d p0{0.0, 0.0, 0.0};
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();  ///< applied first (e.g. camera looking down)
  double ax = 0.4, ay = 0.25, az = 0.05;             ///< position amplitudes [m]
  double wx = 0.9, wy = 1.3, wz = 1.7;               ///< position frequencies [rad/s]
  double yaw_a = 0.3, pitch_a = 0.1, roll_a = 0.12;  ///< angle amplitudes [rad]
  double yaw_w = 0.7, pitch_w = 1.1, roll_w = 1.5;

  [[nodiscard]] Eigen::Vector3d p(double t) const {
    return p0 +
           Eigen::Vector3d(ax * std::sin(wx * t), ay * std::sin(wy * t), az * std::sin(wz * t));
  }
  [[nodiscard]] Eigen::Vector3d v(double t) const {
    return {ax * wx * std::cos(wx * t), ay * wy * std::cos(wy * t), az * wz * std::cos(wz * t)};
  }
  [[nodiscard]] Eigen::Vector3d a(double t) const {
    return {-ax * wx * wx * std::sin(wx * t), -ay * wy * wy * std::sin(wy * t),
            -az * wz * wz * std::sin(wz * t)};
  }
  [[nodiscard]] Eigen::Vector3d angles(double t) const {  // roll, pitch, yaw
    return {roll_a * std::sin(roll_w * t), pitch_a * std::sin(pitch_w * t),
            yaw_a * std::sin(yaw_w * t)};
  }
  [[nodiscard]] Eigen::Vector3d angle_rates(double t) const {
    return {roll_a * roll_w * std::cos(roll_w * t), pitch_a * pitch_w * std::cos(pitch_w * t),
            yaw_a * yaw_w * std::cos(yaw_w * t)};
  }
  [[nodiscard]] Eigen::Matrix3d R(double t) const {
    const Eigen::Vector3d e = angles(t);
    return (Eigen::AngleAxisd(e.z(), Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX()))
               .toRotationMatrix() *
           R0;
  }
  /// Body angular rate (in b).
  [[nodiscard]] Eigen::Vector3d omega_b(double t) const {
    const Eigen::Vector3d e = angles(t), d = angle_rates(t);
    const Eigen::Matrix3d Rx =
        Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d Ry =
        Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()).toRotationMatrix();
    // R' = R [w_b]x with R = Rz Ry Rx R0: w in the frame after Rx is Rx^T Ry^T z yaw' + Rx^T y
    // pitch' + x roll'; then rotated by R0^T.
    const Eigen::Vector3d w_inner = (Ry * Rx).transpose() * Eigen::Vector3d::UnitZ() * d.z() +
                                    Rx.transpose() * Eigen::Vector3d::UnitY() * d.y() +
                                    Eigen::Vector3d::UnitX() * d.x();
    return R0.transpose() * w_inner;
  }
  /// Exact IMU sample (specific force, body rate) with gravity g_w = (0, 0, -g).
  [[nodiscard]] ImuSample imu(TimeNs t_ns, double g = 9.81) const {
    const double t = static_cast<double>(t_ns) * 1e-9;
    ImuSample s;
    s.t_ns = t_ns;
    s.acc = R(t).transpose() * (a(t) - Eigen::Vector3d(0.0, 0.0, -g));
    s.gyro = omega_b(t);
    return s;
  }
};

/// Options of the synthetic floor scene (FrameTracks + IMU) used by the back-end tests/bench.
struct SimOptions {
  double fps = 20.0;
  double duration_s = 6.0;
  double imu_hz = 200.0;
  double pixel_noise = 0.3;
  double stereo_miss = 0.3;  ///< probability a stereo match is missing
  int max_track_length = 20;
  int n_points = 1500;
  unsigned seed = 5;
};

struct SimData {
  std::vector<FrameTracks> frames;
  std::vector<std::vector<ImuSample>> imu;  ///< per frame, samples in (t_prev, t]
  std::vector<Eigen::Isometry3d> gt;        ///< T_w_b per frame
};

inline Trajectory floor_trajectory() {
  Trajectory tr;
  tr.p0 = Eigen::Vector3d(0.0, 0.0, 1.5);
  tr.R0 = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // looking down
  return tr;
}

inline SimData simulate(const StereoRig& rig, const SimOptions& o,
                        const Trajectory& tr = floor_trajectory()) {
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> u(-2.6, 2.6), u01(0.0, 1.0);
  std::normal_distribution<double> n(0.0, o.pixel_noise);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < o.n_points; ++i) pts.emplace_back(u(rng), u(rng), 0.0);
  std::vector<int> track_start(pts.size(), -1), track_gen(pts.size(), 0);
  SimData d;
  const TimeNs dt_frame = static_cast<TimeNs>(1e9 / o.fps);
  const TimeNs dt_imu = static_cast<TimeNs>(1e9 / o.imu_hz);
  TimeNs t_imu = 0;
  const int nframes = static_cast<int>(o.duration_s * o.fps);
  for (int k = 0; k < nframes; ++k) {
    const TimeNs t = 100'000'000 + k * dt_frame;
    const double ts = static_cast<double>(t) * 1e-9;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = tr.R(ts);
    T.translation() = tr.p(ts);
    d.gt.push_back(T);
    const Eigen::Isometry3d T_cl_w = (T * rig.T_b_cl).inverse();
    FrameTracks ft;
    ft.t_ns = t;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector3d pc = T_cl_w * pts[i];
      Eigen::Vector2d uv;
      if (pc.z() < 0.1 || !rig.left->project(pc, uv) || !rig.left->in_image(uv, 4.0)) {
        track_start[i] = -1;
        continue;
      }
      if (track_start[i] < 0 || k - track_start[i] >= o.max_track_length) {
        track_start[i] = k;
        ++track_gen[i];
      }
      FeatureObservation f;
      f.id = static_cast<std::uint64_t>(i) * 1000 + static_cast<std::uint64_t>(track_gen[i]);
      f.age = k - track_start[i];
      f.uv_left = uv + Eigen::Vector2d(n(rng), n(rng));
      if (!rig.left->undistort(f.uv_left, f.xn_left)) continue;
      Eigen::Vector2d uvr;
      if (u01(rng) >= o.stereo_miss && rig.right->project(rig.T_cr_cl * pc, uvr) &&
          rig.right->in_image(uvr, 4.0)) {
        uvr += Eigen::Vector2d(n(rng), n(rng));
        Eigen::Vector2d xr;
        if (rig.right->undistort(uvr, xr)) {
          f.uv_right = uvr;
          f.xn_right = xr;
        }
      }
      ft.features.push_back(f);
    }
    d.frames.push_back(std::move(ft));
    std::vector<ImuSample> imu;
    while (t_imu <= t) {
      imu.push_back(tr.imu(t_imu));
      t_imu += dt_imu;
    }
    d.imu.push_back(std::move(imu));
  }
  return d;
}

}  // namespace aquaev::backend::test
