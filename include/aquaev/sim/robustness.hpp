#pragma once
/// \file Randomised scenarios for `aquaev bench robustness`: the ranges of config/robustness.yaml
/// (one ParamRange per drawn quantity), the deterministic draw of one Scenario per seed, and the
/// calibration errors written into the SLAM's calibration (docs/simulator.md, "Randomised
/// scenarios"). Core only: reading the YAML file is io::load_yaml_file on RobustnessRanges.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "aquaev/core/params.hpp"
#include "aquaev/sim/scenario.hpp"

namespace aquaev::sim {

/// How a value is drawn from [min, max].
enum class Distribution {
  kUniform,     ///< uniform in [min, max]
  kLogUniform,  ///< exp(uniform in [log min, log max]); min > 0
};

/// One drawn quantity: [min, max] and a distribution; min == max makes it a constant. Integer
/// quantities (counts) are drawn uniformly from the integers in [min, max] (dist must be uniform).
struct ParamRange {
  double min = 0.0;
  double max = 0.0;
  Distribution dist = Distribution::kUniform;
  template <class V>
  void visit(V& v) {
    v("min", min, params::any());
    v("max", max, params::any());
    params::choice(
        v, "dist", dist,
        {{"uniform", Distribution::kUniform}, {"log_uniform", Distribution::kLogUniform}});
  }
  friend bool operator==(const ParamRange&, const ParamRange&) = default;
};

/// Both cameras (346 x 260, DAVIS346). The right camera gets its own distortion draws.
struct CameraRanges {
  ParamRange focal_px{200.0, 420.0};          ///< left fx
  ParamRange aspect{-0.005, 0.005};           ///< fy / fx - 1 (each camera)
  ParamRange right_focal_rel{-0.01, 0.01};    ///< right fx / left fx - 1
  ParamRange principal_offset_px{-6.0, 6.0};  ///< cx, cy minus the image centre (each drawn)
  ParamRange k1{-0.15, 0.08};                 ///< radtan k1 (each camera)
  ParamRange k2{-0.03, 0.03};                 ///< radtan k2 (each camera)
  ParamRange p{-1e-3, 1e-3};                  ///< radtan p1, p2 (each drawn, each camera)
  template <class V>
  void visit(V& v) {
    v.section("focal_px", focal_px);
    v.section("aspect", aspect);
    v.section("right_focal_rel", right_focal_rel);
    v.section("principal_offset_px", principal_offset_px);
    v.section("k1", k1);
    v.section("k2", k2);
    v.section("p", p);
  }
  friend bool operator==(const CameraRanges&, const CameraRanges&) = default;
};

/// Baseline and mounting.
struct RigRanges {
  ParamRange baseline_m{0.08, 0.25};
  ParamRange mount_tilt_deg{0.0, 3.0};        ///< angle of the left camera's axis from straight
                                              ///< down, in a uniformly drawn direction
  ParamRange mount_yaw_deg{-3.0, 3.0};        ///< rotation about the optical axis
  ParamRange stereo_rotation_deg{-0.5, 0.5};  ///< each angle of rig.right_rpy_deg
  ParamRange lever_arm_m{-0.12, 0.12};        ///< each component of rig.t_b_cl_m
  template <class V>
  void visit(V& v) {
    v.section("baseline_m", baseline_m);
    v.section("mount_tilt_deg", mount_tilt_deg);
    v.section("mount_yaw_deg", mount_yaw_deg);
    v.section("stereo_rotation_deg", stereo_rotation_deg);
    v.section("lever_arm_m", lever_arm_m);
  }
  friend bool operator==(const RigRanges&, const RigRanges&) = default;
};

/// Floor texture mix (the four material weights are normalised by the scene), boards, relief.
struct SceneRanges {
  ParamRange p_sand{0.1, 1.0};
  ParamRange p_cobble{0.0, 1.0};
  ParamRange p_coral{0.0, 0.5};
  ParamRange p_cloth{0.0, 0.3};
  ParamRange coral_period_m{0.04, 0.07};
  ParamRange boards{0.0, 1.0};  ///< integer: checkerboards and tag boards (each drawn)
  ParamRange relief_m{0.0, 0.08};
  template <class V>
  void visit(V& v) {
    v.section("p_sand", p_sand);
    v.section("p_cobble", p_cobble);
    v.section("p_coral", p_coral);
    v.section("p_cloth", p_cloth);
    v.section("coral_period_m", coral_period_m);
    v.section("boards", boards);
    v.section("relief_m", relief_m);
  }
  friend bool operator==(const SceneRanges&, const SceneRanges&) = default;
};

/// Light and turbidity.
struct WaterRanges {
  ParamRange light_level{0.2, 1.0};
  ParamRange attenuation_per_m{0.2, 0.7};
  ParamRange backscatter{0.1, 0.6};
  ParamRange caustic_amplitude{0.05, 0.3};
  template <class V>
  void visit(V& v) {
    v.section("light_level", light_level);
    v.section("attenuation_per_m", attenuation_per_m);
    v.section("backscatter", backscatter);
    v.section("caustic_amplitude", caustic_amplitude);
  }
  friend bool operator==(const WaterRanges&, const WaterRanges&) = default;
};

/// Relative weights of the trajectory shapes (non-negative, not all zero).
struct ShapeWeights {
  double line = 1.0, loop = 1.0, cross = 1.0, free = 1.0;
  template <class V>
  void visit(V& v) {
    v("line", line, params::non_negative());
    v("loop", loop, params::non_negative());
    v("cross", cross, params::non_negative());
    v("free", free, params::non_negative());
  }
  friend bool operator==(const ShapeWeights&, const ShapeWeights&) = default;
};

/// The robot's motion.
struct MotionRanges {
  ShapeWeights shape;
  ParamRange speed_mps{0.08, 0.45};
  ParamRange speed_variation{0.0, 0.6};
  ParamRange speed_period_s{6.0, 14.0};
  ParamRange extent_x_m{0.8, 1.5};
  ParamRange extent_y_m{0.4, 1.0};
  ParamRange altitude_m{0.7, 1.8};
  ParamRange altitude_amplitude_m{0.0, 0.15};
  ParamRange yaw_amplitude_deg{5.0, 40.0};
  ParamRange yaw_period_s{8.0, 20.0};
  ParamRange tilt_amplitude_deg{1.0, 5.0};
  ParamRange tilt_period_s{3.0, 8.0};
  ParamRange start_hover_s{0.0, 2.0};
  ParamRange stops{0.0, 3.0};  ///< integer
  ParamRange stop_duration_s{1.0, 3.0};
  ParamRange stop_ramp_s{0.6, 1.5};
  template <class V>
  void visit(V& v) {
    v.section("shape", shape);
    v.section("speed_mps", speed_mps);
    v.section("speed_variation", speed_variation);
    v.section("speed_period_s", speed_period_s);
    v.section("extent_x_m", extent_x_m);
    v.section("extent_y_m", extent_y_m);
    v.section("altitude_m", altitude_m);
    v.section("altitude_amplitude_m", altitude_amplitude_m);
    v.section("yaw_amplitude_deg", yaw_amplitude_deg);
    v.section("yaw_period_s", yaw_period_s);
    v.section("tilt_amplitude_deg", tilt_amplitude_deg);
    v.section("tilt_period_s", tilt_period_s);
    v.section("start_hover_s", start_hover_s);
    v.section("stops", stops);
    v.section("stop_duration_s", stop_duration_s);
    v.section("stop_ramp_s", stop_ramp_s);
  }
  friend bool operator==(const MotionRanges&, const MotionRanges&) = default;
};

/// The event pixels and their noise.
struct EventRanges {
  ParamRange contrast{0.2, 0.4};           ///< ON threshold
  ParamRange contrast_off_rel{-0.1, 0.1};  ///< OFF threshold / ON threshold - 1
  ParamRange threshold_mismatch{0.02, 0.06};
  ParamRange refractory_us{10.0, 200.0, Distribution::kLogUniform};
  ParamRange ba_rate_hz{0.05, 0.5, Distribution::kLogUniform};  ///< at light_level 1
  ParamRange ba_light_exponent{0.86, 0.86};
  ParamRange hot_pixels{0.0, 20.0};  ///< integer
  ParamRange hot_pixel_rate_hz{50.0, 500.0, Distribution::kLogUniform};
  template <class V>
  void visit(V& v) {
    v.section("contrast", contrast);
    v.section("contrast_off_rel", contrast_off_rel);
    v.section("threshold_mismatch", threshold_mismatch);
    v.section("refractory_us", refractory_us);
    v.section("ba_rate_hz", ba_rate_hz);
    v.section("ba_light_exponent", ba_light_exponent);
    v.section("hot_pixels", hot_pixels);
    v.section("hot_pixel_rate_hz", hot_pixel_rate_hz);
  }
  friend bool operator==(const EventRanges&, const EventRanges&) = default;
};

/// IMU noise densities and turn-on biases (sigma per axis of the initial bias).
struct ImuRanges {
  ParamRange acc_noise_density{1.5e-3, 4e-3};
  ParamRange gyro_noise_density{1e-4, 4e-4};
  ParamRange initial_acc_bias{0.02, 0.2};
  ParamRange initial_gyro_bias{0.002, 0.02};
  template <class V>
  void visit(V& v) {
    v.section("acc_noise_density", acc_noise_density);
    v.section("gyro_noise_density", gyro_noise_density);
    v.section("initial_acc_bias", initial_acc_bias);
    v.section("initial_gyro_bias", initial_gyro_bias);
  }
  friend bool operator==(const ImuRanges&, const ImuRanges&) = default;
};

/// Errors of the calibration given to the SLAM, relative to the simulated truth (each drawn per
/// camera or per angle; all zero = the true calibration).
struct CalibrationErrorRanges {
  ParamRange focal_rel{-0.01, 0.01};             ///< fx and fy scaled by 1 + e (each camera)
  ParamRange principal_point_px{-2.0, 2.0};      ///< added to cx and cy (each drawn)
  ParamRange extrinsic_rotation_deg{-0.5, 0.5};  ///< added to each angle of rig.cl_rpy_deg
  ParamRange stereo_rotation_deg{-0.05, 0.05};   ///< added to each angle of rig.right_rpy_deg
  template <class V>
  void visit(V& v) {
    v.section("focal_rel", focal_rel);
    v.section("principal_point_px", principal_point_px);
    v.section("extrinsic_rotation_deg", extrinsic_rotation_deg);
    v.section("stereo_rotation_deg", stereo_rotation_deg);
  }
  friend bool operator==(const CalibrationErrorRanges&, const CalibrationErrorRanges&) = default;
};

/// config/robustness.yaml.
struct RobustnessRanges {
  double duration_s = 20.0;  ///< of each sequence (the bench's --duration overrides it)
  CameraRanges camera;
  RigRanges rig;
  SceneRanges scene;
  WaterRanges water;
  MotionRanges motion;
  EventRanges events;
  ImuRanges imu;
  CalibrationErrorRanges calibration_error;
  template <class V>
  void visit(V& v) {
    v("duration_s", duration_s, params::open_closed(0.0, 3600.0));
    v.section("camera", camera);
    v.section("rig", rig);
    v.section("scene", scene);
    v.section("water", water);
    v.section("motion", motion);
    v.section("events", events);
    v.section("imu", imu);
    v.section("calibration_error", calibration_error);
  }
  friend bool operator==(const RobustnessRanges&, const RobustnessRanges&) = default;
};

/// Throws ConfigError naming the key when a range is empty (min > max), a log-uniform range does
/// not have min > 0, an integer range has non-integer bounds or is not uniform, or every shape
/// weight is zero.
void validate(const RobustnessRanges& ranges);

/// One drawn sequence: the scenario to simulate, the scenario whose rig is the SLAM's calibration
/// (the same with the calibration errors applied; make_rig of it gives the calibration to write),
/// and every drawn value by name ("camera.focal_px", ...), in a fixed order.
struct DrawnSequence {
  Scenario scenario;
  Scenario calibration;
  std::vector<std::pair<std::string, double>> parameters;
};

/// Draws the sequence of `seed` (deterministic on any platform: each quantity has its own
/// sim::Rng stream derived from the seed and the quantity's name, and every value is rounded to
/// the 10 significant digits scenario.yaml keeps). The scenario is named "robust/<seed>", has
/// seed `seed` and lasts `duration_s` (ranges.duration_s when <= 0).
DrawnSequence draw_sequence(const RobustnessRanges& ranges, std::int64_t seed,
                            double duration_s = 0.0);

}  // namespace aquaev::sim
