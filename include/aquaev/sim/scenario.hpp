#pragma once
/// \file Options of the underwater stereo event simulator: one scenario file
/// (config/scenarios/*.yaml) fills one Scenario. Every number the simulator uses is here, with its
/// default; docs/simulator.md explains the models they parametrise.

#include <cstdint>
#include <string>
#include <vector>

#include "aquaev/core/params.hpp"

namespace aquaev::sim {

/// One pinhole-radtan camera (Kalibr conventions).
struct CameraOptions {
  int width = 346;
  int height = 260;
  double fx = 250.0, fy = 250.0;
  double cx = 172.5, cy = 129.5;
  std::vector<double> distortion{-0.06, 0.012, 4.0e-4, -3.0e-4};  ///< k1 k2 p1 p2
  template <class V>
  void visit(V& v) {
    v("width", width, params::in(16, 4096));
    v("height", height, params::in(16, 4096));
    v("fx", fx, params::positive());
    v("fy", fy, params::positive());
    v("cx", cx, params::any());
    v("cy", cy, params::any());
    v("distortion", distortion, params::in(-1.0, 1.0));
  }
  friend bool operator==(const CameraOptions&, const CameraOptions&) = default;
};

/// The stereo rig: two cameras, baseline and the camera-IMU extrinsic.
struct RigOptions {
  CameraOptions left;
  CameraOptions right{346, 260, 251.0, 250.5, 173.0, 130.0, {-0.055, 0.010, -2.0e-4, 3.0e-4}};
  double baseline_m = 0.2;  ///< right camera at +baseline along the left camera's x axis
  /// Small rotation of the right camera w.r.t. the left one (roll pitch yaw about x y z) [deg].
  std::vector<double> right_rpy_deg{0.15, -0.25, 0.1};
  /// Left camera position in the body (IMU) frame [m]. Body: x forward, y left, z up.
  std::vector<double> t_b_cl_m{0.05, 0.1, -0.04};
  /// Misalignment of the left camera w.r.t. the nominal downward mounting [deg].
  std::vector<double> cl_rpy_deg{0.3, -0.4, 0.5};
  template <class V>
  void visit(V& v) {
    v.section("left", left);
    v.section("right", right);
    v("baseline_m", baseline_m, params::in(0.01, 1.0));
    v("right_rpy_deg", right_rpy_deg, params::in(-10.0, 10.0));
    v("t_b_cl_m", t_b_cl_m, params::in(-1.0, 1.0));
    v("cl_rpy_deg", cl_rpy_deg, params::in(-10.0, 10.0));
  }
  friend bool operator==(const RigOptions&, const RigOptions&) = default;
};

/// The pool floor and its procedural textures.
struct SceneOptions {
  int texture_px = 2048;     ///< floor texture side [texels]
  double texel_m = 0.003;    ///< texel size [m] (about 1 px at 0.75 m depth with f = 250 px)
  double pool_half_m = 2.5;  ///< textured pool floor is [-h, h]^2; beyond it pool tiles
  double region_m = 0.8;     ///< size of the material regions (Voronoi cells)
  double p_sand = 0.35;      ///< probability of each material for a region (normalised)
  double p_cobble = 0.35;
  double p_coral = 0.2;
  double p_cloth = 0.1;
  int checkerboards = 1;         ///< calibration checkerboards lying on the floor
  int tag_boards = 1;            ///< AprilTag-like boards
  double coral_period_m = 0.05;  ///< lattice period of the repetitive coral pattern
  double cobble_size_m = 0.06;   ///< mean cobble diameter
  double relief_m = 0.03;        ///< amplitude of the gentle floor relief (0 = flat)
  double relief_wavelength_m = 1.5;
  template <class V>
  void visit(V& v) {
    v("texture_px", texture_px, params::in(256, 8192));
    v("texel_m", texel_m, params::in(5e-4, 0.05));
    v("pool_half_m", pool_half_m, params::positive());
    v("region_m", region_m, params::positive());
    v("p_sand", p_sand, params::non_negative());
    v("p_cobble", p_cobble, params::non_negative());
    v("p_coral", p_coral, params::non_negative());
    v("p_cloth", p_cloth, params::non_negative());
    v("checkerboards", checkerboards, params::in(0, 20));
    v("tag_boards", tag_boards, params::in(0, 20));
    v("coral_period_m", coral_period_m, params::positive());
    v("cobble_size_m", cobble_size_m, params::positive());
    v("relief_m", relief_m, params::in(0.0, 0.3));
    v("relief_wavelength_m", relief_wavelength_m, params::positive());
  }
  friend bool operator==(const SceneOptions&, const SceneOptions&) = default;
};

/// Underwater image formation applied before the log (see docs/simulator.md).
struct WaterOptions {
  double light_level = 1.0;         ///< 1 = well lit pool, 0.05 = nearly dark
  double attenuation_per_m = 0.3;   ///< c in exp(-c d), d = range camera-floor
  double backscatter = 0.25;        ///< veil radiance (times light_level) at infinite range
  double dark_level = 0.01;         ///< photoreceptor dark signal added before the log
  double caustic_amplitude = 0.25;  ///< relative modulation of the floor irradiance
  double caustic_scale_m = 0.35;    ///< size of one caustic cell pattern tile
  double caustic_speed_mps = 0.08;  ///< drift of the two caustic layers on the floor
  template <class V>
  void visit(V& v) {
    v("light_level", light_level, params::open_closed(0.0, 10.0));
    v("attenuation_per_m", attenuation_per_m, params::non_negative());
    v("backscatter", backscatter, params::non_negative());
    v("dark_level", dark_level, params::positive());
    v("caustic_amplitude", caustic_amplitude, params::in(0.0, 1.0));
    v("caustic_scale_m", caustic_scale_m, params::positive());
    v("caustic_speed_mps", caustic_speed_mps, params::non_negative());
  }
  friend bool operator==(const WaterOptions&, const WaterOptions&) = default;
};

/// Trajectory shapes ("trajectory complexity").
enum class Shape { kLine, kLoop, kCross, kFree };

/// The robot's motion: a smooth path, time-warped for a varying speed, plus attitude oscillations.
struct MotionOptions {
  Shape shape = Shape::kLoop;
  bool still = false;            ///< the robot hovers at its start pose
  double speed_mps = 0.2;        ///< mean speed along the path
  double speed_variation = 0.5;  ///< 0 = constant speed, 1 = stops periodically
  double speed_period_s = 8.0;   ///< period of the speed variation
  std::vector<double> center_m{0.0, 0.0};
  std::vector<double> extent_m{1.2, 0.8};  ///< half extents of the path in x and y
  double altitude_m = 1.2;                 ///< camera height over the floor (mean)
  double altitude_amplitude_m = 0.1;
  double yaw_amplitude_deg = 15.0;
  double yaw_period_s = 12.0;
  double tilt_amplitude_deg = 3.0;  ///< roll and pitch oscillation
  double tilt_period_s = 5.0;
  /// Hovers and full stops: the robot stands exactly still (zero velocity and body rate) for
  /// start_hover_s at the start and for `stops` periods placed from the seed inside the sequence,
  /// each lasting uniform [stop_duration_s[0], stop_duration_s[1]]; it decelerates and accelerates
  /// smoothly over stop_ramp_s around each. Stops that do not fit (1 s of motion between them)
  /// are left out; info.json lists the ones placed. 0 / 0 = the motion of older versions.
  double start_hover_s = 0.0;
  int stops = 0;
  std::vector<double> stop_duration_s{2.0, 2.0};
  double stop_ramp_s = 1.0;
  template <class V>
  void visit(V& v) {
    params::choice(v, "shape", shape,
                   {{"line", Shape::kLine},
                    {"loop", Shape::kLoop},
                    {"cross", Shape::kCross},
                    {"free", Shape::kFree}});
    v("still", still);
    v("speed_mps", speed_mps, params::in(0.0, 5.0));
    v("speed_variation", speed_variation, params::in(0.0, 1.0));
    v("speed_period_s", speed_period_s, params::positive());
    v("center_m", center_m, params::in(-3.0, 3.0));
    v("extent_m", extent_m, params::in(0.0, 3.0));
    v("altitude_m", altitude_m, params::in(0.2, 3.0));
    v("altitude_amplitude_m", altitude_amplitude_m, params::in(0.0, 1.0));
    v("yaw_amplitude_deg", yaw_amplitude_deg, params::in(0.0, 720.0));
    v("yaw_period_s", yaw_period_s, params::positive());
    v("tilt_amplitude_deg", tilt_amplitude_deg, params::in(0.0, 45.0));
    v("tilt_period_s", tilt_period_s, params::positive());
    v("start_hover_s", start_hover_s, params::in(0.0, 3600.0));
    v("stops", stops, params::in(0, 1000));
    v("stop_duration_s", stop_duration_s, params::in(0.0, 3600.0));
    v("stop_ramp_s", stop_ramp_s, params::in(0.01, 60.0));
  }
  friend bool operator==(const MotionOptions&, const MotionOptions&) = default;
};

/// The event pixel model (ESIM-style) and sensor noise.
struct EventOptions {
  double contrast_on = 0.3;          ///< ON threshold in log intensity
  double contrast_off = 0.3;         ///< OFF threshold in log intensity
  double threshold_mismatch = 0.03;  ///< per-pixel relative sigma of the thresholds
  double refractory_us = 50.0;       ///< dead time after an event of the same pixel
  double ba_rate_hz = 0.1;           ///< background activity per pixel at light_level 1
  double ba_light_exponent = 0.5;    ///< BA rate scales as light_level^-exponent
  double hot_pixel_fraction = 5e-5;  ///< fraction of pixels that fire continuously
  int hot_pixels = -1;               ///< number of hot pixels; -1 = hot_pixel_fraction decides
  double hot_pixel_rate_hz = 200.0;
  double max_pixel_motion_px = 0.5;  ///< render often enough that no pixel moves more than this
  double max_render_interval_ms = 2.0;
  double min_render_interval_us = 10.0;
  template <class V>
  void visit(V& v) {
    v("contrast_on", contrast_on, params::in(0.01, 2.0));
    v("contrast_off", contrast_off, params::in(0.01, 2.0));
    v("threshold_mismatch", threshold_mismatch, params::in(0.0, 0.5));
    v("refractory_us", refractory_us, params::non_negative());
    v("ba_rate_hz", ba_rate_hz, params::non_negative());
    v("ba_light_exponent", ba_light_exponent, params::in(0.0, 3.0));
    v("hot_pixel_fraction", hot_pixel_fraction, params::in(0.0, 0.1));
    v("hot_pixels", hot_pixels, params::in(-1, 100000));
    v("hot_pixel_rate_hz", hot_pixel_rate_hz, params::non_negative());
    v("max_pixel_motion_px", max_pixel_motion_px, params::in(0.01, 5.0));
    v("max_render_interval_ms", max_render_interval_ms, params::positive());
    v("min_render_interval_us", min_render_interval_us, params::positive());
  }
  friend bool operator==(const EventOptions&, const EventOptions&) = default;
};

/// IMU noise (Kalibr imu.yaml densities) and the initial biases' scale.
struct ImuOptions {
  double rate_hz = 1000.0;
  double acc_noise_density = 2.0e-3;   ///< [m/s^2/sqrt(Hz)]
  double acc_random_walk = 3.0e-4;     ///< [m/s^3/sqrt(Hz)]
  double gyro_noise_density = 1.7e-4;  ///< [rad/s/sqrt(Hz)]
  double gyro_random_walk = 2.0e-5;    ///< [rad/s^2/sqrt(Hz)]
  double initial_acc_bias = 0.03;      ///< sigma of each initial accelerometer bias component
  double initial_gyro_bias = 0.003;    ///< sigma of each initial gyro bias component
  double gravity = 9.81;
  template <class V>
  void visit(V& v) {
    v("rate_hz", rate_hz, params::in(10.0, 10000.0));
    v("acc_noise_density", acc_noise_density, params::non_negative());
    v("acc_random_walk", acc_random_walk, params::non_negative());
    v("gyro_noise_density", gyro_noise_density, params::non_negative());
    v("gyro_random_walk", gyro_random_walk, params::non_negative());
    v("initial_acc_bias", initial_acc_bias, params::non_negative());
    v("initial_gyro_bias", initial_gyro_bias, params::non_negative());
    v("gravity", gravity, params::positive());
  }
  friend bool operator==(const ImuOptions&, const ImuOptions&) = default;
};

/// Message rates and names of the written dataset.
struct OutputOptions {
  double event_rate_hz = 60.0;  ///< event messages (and StereoEventPacket) per second
  double gt_rate_hz = 120.0;
  std::int64_t start_time_ns = 1'700'000'000'000'000'000;  ///< stamp of t = 0 (2023-11-14)
  std::string left_topic = "/davis_left/events";
  std::string right_topic = "/davis_right/events";
  std::string imu_topic = "/davis_left/imu";
  std::string gt_topic = "/gt/pose";
  template <class V>
  void visit(V& v) {
    v("event_rate_hz", event_rate_hz, params::in(1.0, 10000.0));
    v("gt_rate_hz", gt_rate_hz, params::in(1.0, 10000.0));
    v("start_time_ns", start_time_ns, params::positive());
    v("left_topic", left_topic);
    v("right_topic", right_topic);
    v("imu_topic", imu_topic);
    v("gt_topic", gt_topic);
  }
  friend bool operator==(const OutputOptions&, const OutputOptions&) = default;
};

/// A whole simulated sequence.
struct Scenario {
  std::string name = "custom";
  std::string description;
  std::string difficulty;  ///< robot motion . trajectory complexity . texture (paper Table I)
  double duration_s = 20.0;
  std::int64_t seed = 1;
  int threads = 2;  ///< 1 or 2: left and right cameras simulated in parallel (same output)
  RigOptions rig;
  SceneOptions scene;
  WaterOptions water;
  MotionOptions motion;
  EventOptions events;
  ImuOptions imu;
  OutputOptions output;
  template <class V>
  void visit(V& v) {
    v("name", name);
    v("description", description);
    v("difficulty", difficulty);
    v("duration_s", duration_s, params::open_closed(0.0, 3600.0));
    v("seed", seed, params::non_negative());
    v("threads", threads, params::in(1, 2));
    v.section("rig", rig);
    v.section("scene", scene);
    v.section("water", water);
    v.section("motion", motion);
    v.section("events", events);
    v.section("imu", imu);
    v.section("output", output);
  }
  friend bool operator==(const Scenario&, const Scenario&) = default;
};

}  // namespace aquaev::sim
