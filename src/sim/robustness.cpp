#include "aquaev/sim/robustness.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "aquaev/core/error.hpp"
#include "aquaev/sim/random.hpp"

namespace aquaev::sim {

namespace {

/// Quantities drawn as integers.
const std::set<std::string>& integer_ranges() {
  static const std::set<std::string> names{"scene.boards", "motion.stops", "events.hot_pixels"};
  return names;
}

/// Visits RobustnessRanges and checks every ParamRange with its full key.
class RangeChecker {
 public:
  template <class T, class... R>
  void operator()(std::string_view, T&, const R&...) {}
  void choice(std::string_view, std::string&, const std::vector<std::string>&) {}
  void section(std::string_view key, ParamRange& r) {
    const std::string name = prefix_ + std::string(key);
    auto fail = [&](const std::string& why) { throw ConfigError(name + ": " + why); };
    if (!std::isfinite(r.min) || !std::isfinite(r.max)) fail("min and max must be finite");
    if (r.min > r.max) fail("min must not exceed max");
    if (r.dist == Distribution::kLogUniform && r.min <= 0.0) fail("log_uniform needs min > 0");
    if (integer_ranges().count(name) != 0) {
      if (r.dist != Distribution::kUniform) fail("an integer quantity is drawn uniformly");
      if (r.min != std::floor(r.min) || r.max != std::floor(r.max) || r.min < 0.0)
        fail("an integer quantity needs non-negative integer bounds");
    }
  }
  void section(std::string_view key, ShapeWeights& w) {
    if (w.line + w.loop + w.cross + w.free <= 0.0)
      throw ConfigError(prefix_ + std::string(key) + ": at least one weight must be positive");
  }
  template <class S>
  void section(std::string_view key, S& sub) {
    const std::string saved = prefix_;
    prefix_ += std::string(key) + ".";
    sub.visit(*this);
    prefix_ = saved;
  }

 private:
  std::string prefix_;
};

/// FNV-1a of a name: the label of its random stream.
std::uint64_t name_hash(const std::string& name) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

/// The value scenario.yaml keeps (params::YamlPrinter prints 10 significant digits), so that the
/// simulated scenario, the one re-read from scenario.yaml and the recorded parameters agree.
double round10(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return std::stod(s.str());
}

/// Draws the named quantities of one seed and records them.
class Drawer {
 public:
  explicit Drawer(std::uint64_t seed) : seed_(seed) {}
  double real(const std::string& name, const ParamRange& r) {
    Rng rng(derive_seed(seed_, name_hash(name)));
    const double u = rng.uniform();
    double v = r.min;
    if (r.max > r.min) {
      v = r.dist == Distribution::kLogUniform
              ? std::exp(std::log(r.min) + (std::log(r.max) - std::log(r.min)) * u)
              : r.min + (r.max - r.min) * u;
    }
    return record(name, std::min(r.max, std::max(r.min, round10(v))));
  }
  int integer(const std::string& name, const ParamRange& r) {
    Rng rng(derive_seed(seed_, name_hash(name)));
    const auto lo = static_cast<std::int64_t>(r.min), hi = static_cast<std::int64_t>(r.max);
    const auto v =
        lo + static_cast<std::int64_t>(rng.below(static_cast<std::uint64_t>(hi - lo + 1)));
    return static_cast<int>(record(name, static_cast<double>(v)));
  }
  /// Uniform in [0, 1) from the named stream (for choices and directions).
  double unit(const std::string& name) {
    Rng rng(derive_seed(seed_, name_hash(name)));
    return rng.uniform();
  }
  double record(const std::string& name, double v) {
    parameters.emplace_back(name, v);
    return v;
  }
  std::vector<std::pair<std::string, double>> parameters;

 private:
  std::uint64_t seed_;
};

void draw_camera(Drawer& d, const CameraRanges& r, const std::string& cam, double fx,
                 CameraOptions& c) {
  c.width = 346;
  c.height = 260;
  c.fx = fx;
  c.fy = round10(fx * (1.0 + d.real("camera." + cam + ".aspect", r.aspect)));
  d.record("camera." + cam + ".fy", c.fy);
  c.cx = round10(172.5 + d.real("camera." + cam + ".cx_offset_px", r.principal_offset_px));
  c.cy = round10(129.5 + d.real("camera." + cam + ".cy_offset_px", r.principal_offset_px));
  c.distortion = {d.real("camera." + cam + ".k1", r.k1), d.real("camera." + cam + ".k2", r.k2),
                  d.real("camera." + cam + ".p1", r.p), d.real("camera." + cam + ".p2", r.p)};
}

}  // namespace

void validate(const RobustnessRanges& ranges) {
  RangeChecker checker;
  auto copy = ranges;
  copy.visit(checker);
}

DrawnSequence draw_sequence(const RobustnessRanges& R, std::int64_t seed, double duration_s) {
  validate(R);
  constexpr double kDeg = 180.0 / std::numbers::pi;
  Drawer d(static_cast<std::uint64_t>(seed));
  Scenario s;
  s.name = "robust/" + std::to_string(seed);
  s.description = "randomised robustness scenario (config/robustness.yaml)";
  s.difficulty = "random";
  s.seed = seed;
  s.duration_s = duration_s > 0 ? duration_s : R.duration_s;

  // Cameras and rig.
  const double fx = d.real("camera.left.fx", R.camera.focal_px);
  draw_camera(d, R.camera, "left", fx, s.rig.left);
  const double fx_r =
      round10(fx * (1.0 + d.real("camera.right.focal_rel", R.camera.right_focal_rel)));
  d.record("camera.right.fx", fx_r);
  draw_camera(d, R.camera, "right", fx_r, s.rig.right);
  s.rig.baseline_m = d.real("rig.baseline_m", R.rig.baseline_m);
  const double tilt = d.real("rig.mount_tilt_deg", R.rig.mount_tilt_deg);
  const double azimuth = round10(360.0 * d.unit("rig.mount_tilt_azimuth"));
  d.record("rig.mount_tilt_azimuth_deg", azimuth);
  const double yaw = d.real("rig.mount_yaw_deg", R.rig.mount_yaw_deg);
  s.rig.cl_rpy_deg = {round10(tilt * std::cos(azimuth / kDeg)),
                      round10(tilt * std::sin(azimuth / kDeg)), yaw};
  s.rig.right_rpy_deg = {d.real("rig.right_roll_deg", R.rig.stereo_rotation_deg),
                         d.real("rig.right_pitch_deg", R.rig.stereo_rotation_deg),
                         d.real("rig.right_yaw_deg", R.rig.stereo_rotation_deg)};
  s.rig.t_b_cl_m = {d.real("rig.t_b_cl_x_m", R.rig.lever_arm_m),
                    d.real("rig.t_b_cl_y_m", R.rig.lever_arm_m),
                    d.real("rig.t_b_cl_z_m", R.rig.lever_arm_m)};

  // Scene and water.
  s.scene.p_sand = d.real("scene.p_sand", R.scene.p_sand);
  s.scene.p_cobble = d.real("scene.p_cobble", R.scene.p_cobble);
  s.scene.p_coral = d.real("scene.p_coral", R.scene.p_coral);
  s.scene.p_cloth = d.real("scene.p_cloth", R.scene.p_cloth);
  if (s.scene.p_sand + s.scene.p_cobble + s.scene.p_coral + s.scene.p_cloth <= 0.0)
    s.scene.p_sand = 1.0;  // all four drawn zero: sand
  s.scene.coral_period_m = d.real("scene.coral_period_m", R.scene.coral_period_m);
  s.scene.checkerboards = d.integer("scene.checkerboards", R.scene.boards);
  s.scene.tag_boards = d.integer("scene.tag_boards", R.scene.boards);
  s.scene.relief_m = d.real("scene.relief_m", R.scene.relief_m);
  s.water.light_level = d.real("water.light_level", R.water.light_level);
  s.water.attenuation_per_m = d.real("water.attenuation_per_m", R.water.attenuation_per_m);
  s.water.backscatter = d.real("water.backscatter", R.water.backscatter);
  s.water.caustic_amplitude = d.real("water.caustic_amplitude", R.water.caustic_amplitude);

  // Motion.
  const auto& w = R.motion.shape;
  const double pick = d.unit("motion.shape") * (w.line + w.loop + w.cross + w.free);
  int shape = 3;
  if (pick < w.line) {
    shape = 0;
  } else if (pick < w.line + w.loop) {
    shape = 1;
  } else if (pick < w.line + w.loop + w.cross) {
    shape = 2;
  }
  d.record("motion.shape", shape);  // 0 line, 1 loop, 2 cross, 3 free
  s.motion.shape = std::array{Shape::kLine, Shape::kLoop, Shape::kCross, Shape::kFree}[shape];
  s.motion.speed_mps = d.real("motion.speed_mps", R.motion.speed_mps);
  s.motion.speed_variation = d.real("motion.speed_variation", R.motion.speed_variation);
  s.motion.speed_period_s = d.real("motion.speed_period_s", R.motion.speed_period_s);
  s.motion.extent_m = {d.real("motion.extent_x_m", R.motion.extent_x_m),
                       d.real("motion.extent_y_m", R.motion.extent_y_m)};
  s.motion.altitude_m = d.real("motion.altitude_m", R.motion.altitude_m);
  s.motion.altitude_amplitude_m =
      d.real("motion.altitude_amplitude_m", R.motion.altitude_amplitude_m);
  s.motion.yaw_amplitude_deg = d.real("motion.yaw_amplitude_deg", R.motion.yaw_amplitude_deg);
  s.motion.yaw_period_s = d.real("motion.yaw_period_s", R.motion.yaw_period_s);
  s.motion.tilt_amplitude_deg = d.real("motion.tilt_amplitude_deg", R.motion.tilt_amplitude_deg);
  s.motion.tilt_period_s = d.real("motion.tilt_period_s", R.motion.tilt_period_s);
  s.motion.start_hover_s = d.real("motion.start_hover_s", R.motion.start_hover_s);
  s.motion.stops = d.integer("motion.stops", R.motion.stops);
  // Each stop's standing time is drawn by the simulator, uniform in this range.
  s.motion.stop_duration_s = {round10(R.motion.stop_duration_s.min),
                              round10(R.motion.stop_duration_s.max)};
  s.motion.stop_ramp_s = d.real("motion.stop_ramp_s", R.motion.stop_ramp_s);

  // Event pixels and IMU.
  s.events.contrast_on = d.real("events.contrast_on", R.events.contrast);
  s.events.contrast_off = round10(
      s.events.contrast_on * (1.0 + d.real("events.contrast_off_rel", R.events.contrast_off_rel)));
  d.record("events.contrast_off", s.events.contrast_off);
  s.events.threshold_mismatch = d.real("events.threshold_mismatch", R.events.threshold_mismatch);
  s.events.refractory_us = d.real("events.refractory_us", R.events.refractory_us);
  s.events.ba_rate_hz = d.real("events.ba_rate_hz", R.events.ba_rate_hz);
  s.events.ba_light_exponent = d.real("events.ba_light_exponent", R.events.ba_light_exponent);
  d.record("events.ba_rate_at_light_hz",
           round10(s.events.ba_rate_hz *
                   std::pow(std::max(s.water.light_level, 1e-3), -s.events.ba_light_exponent)));
  s.events.hot_pixels = d.integer("events.hot_pixels", R.events.hot_pixels);
  s.events.hot_pixel_rate_hz = d.real("events.hot_pixel_rate_hz", R.events.hot_pixel_rate_hz);
  s.imu.acc_noise_density = d.real("imu.acc_noise_density", R.imu.acc_noise_density);
  s.imu.gyro_noise_density = d.real("imu.gyro_noise_density", R.imu.gyro_noise_density);
  s.imu.initial_acc_bias = d.real("imu.initial_acc_bias", R.imu.initial_acc_bias);
  s.imu.initial_gyro_bias = d.real("imu.initial_gyro_bias", R.imu.initial_gyro_bias);

  // The SLAM's calibration: the same rig with drawn errors.
  Scenario c = s;
  const auto& E = R.calibration_error;
  for (const char* cam : {"left", "right"}) {
    CameraOptions& o = std::string(cam) == "left" ? c.rig.left : c.rig.right;
    const double f = d.real(std::string("calibration_error.") + cam + ".focal_rel", E.focal_rel);
    o.fx = round10(o.fx * (1.0 + f));
    o.fy = round10(o.fy * (1.0 + f));
    o.cx = round10(
        o.cx + d.real(std::string("calibration_error.") + cam + ".cx_px", E.principal_point_px));
    o.cy = round10(
        o.cy + d.real(std::string("calibration_error.") + cam + ".cy_px", E.principal_point_px));
  }
  const char* axes[3] = {"roll", "pitch", "yaw"};
  for (int k = 0; k < 3; ++k) {
    c.rig.cl_rpy_deg[k] = round10(
        c.rig.cl_rpy_deg[k] + d.real(std::string("calibration_error.extrinsic_") + axes[k] + "_deg",
                                     E.extrinsic_rotation_deg));
    c.rig.right_rpy_deg[k] = round10(
        c.rig.right_rpy_deg[k] +
        d.real(std::string("calibration_error.stereo_") + axes[k] + "_deg", E.stereo_rotation_deg));
  }
  return {s, c, d.parameters};
}

}  // namespace aquaev::sim
