/// `aquaev config`: load, validate and print the effective configuration, or describe every option.

#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "aquaev/core/params.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"

#include "commands.hpp"

namespace aquaev::app {

namespace {

/// A visitor that lists every option as one row: key path, type, value, allowed values.
class OptionDescriber {
 public:
  struct Row {
    std::string key, type, value, allowed;
  };
  std::vector<Row> rows;

  void operator()(std::string_view key, bool& v) { add(key, "bool", v ? "true" : "false", ""); }
  void operator()(std::string_view key, int& v, const params::Range& r = {}) {
    add(key, "integer", std::to_string(v), r.describe());
  }
  void operator()(std::string_view key, std::int64_t& v, const params::Range& r = {}) {
    add(key, "integer", std::to_string(v), r.describe());
  }
  void operator()(std::string_view key, double& v, const params::Range& r = {}) {
    add(key, "number", yaml_of(key, v), r.describe());
  }
  void operator()(std::string_view key, std::string& v) { add(key, "string", yaml_of(key, v), ""); }
  void operator()(std::string_view key, std::vector<double>& v, const params::Range& r = {}) {
    add(key, "list of numbers", yaml_of(key, v), r.describe());
  }
  void operator()(std::string_view key, std::vector<std::string>& v) {
    add(key, "list of strings", yaml_of(key, v), "");
  }
  void choice(std::string_view key, std::string& name, const std::vector<std::string>& allowed) {
    std::string a = "one of ";
    for (std::size_t i = 0; i < allowed.size(); ++i) a += (i ? ", " : "") + allowed[i];
    add(key, "choice", name, a);
  }
  template <class S>
  void section(std::string_view key, S& sub) {
    prefix_.push_back(std::string(key));
    sub.visit(*this);
    prefix_.pop_back();
  }

 private:
  /// The value exactly as `--print` writes it (the text after "key: ").
  template <class T>
  static std::string yaml_of(std::string_view key, T& v) {
    std::ostringstream s;
    params::YamlPrinter p(s);
    p(key, v);
    std::string line = s.str();
    line = line.substr(key.size() + 2);
    if (!line.empty() && line.back() == '\n') line.pop_back();
    return line;
  }
  void add(std::string_view key, std::string type, std::string value, std::string allowed) {
    std::string path;
    for (const auto& p : prefix_) path += p + ".";
    rows.push_back({path + std::string(key), std::move(type), std::move(value),
                    allowed.empty() ? "any" : std::move(allowed)});
  }
  std::vector<std::string> prefix_;
};

void describe(std::ostream& out, pipeline::Config config) {
  OptionDescriber d;
  config.visit(d);
  std::size_t wk = 3, wt = 4, wv = 5;
  for (const auto& r : d.rows) {
    wk = std::max(wk, r.key.size());
    wt = std::max(wt, r.type.size());
    wv = std::max(wv, r.value.size());
  }
  out << std::left << std::setw(static_cast<int>(wk)) << "key"
      << "  " << std::setw(static_cast<int>(wt)) << "type"
      << "  " << std::setw(static_cast<int>(wv)) << "value"
      << "  allowed\n";
  for (const auto& r : d.rows) {
    out << std::setw(static_cast<int>(wk)) << r.key << "  " << std::setw(static_cast<int>(wt))
        << r.type << "  " << std::setw(static_cast<int>(wv)) << r.value << "  " << r.allowed
        << '\n';
  }
  if (d.rows.empty()) out << "(no options registered)\n";
}

std::string vec(const std::vector<double>& v) {
  std::ostringstream s;
  s << '[';
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  return s.str() + "]";
}

/// A readable summary of a loaded calibration (what the pipeline will use).
void print_rig(std::ostream& out, const std::string& path, const StereoRig& rig) {
  out << path << ": valid stereo calibration\n";
  const auto cam = [&](const char* name, const CameraModel& c, const std::string& topic) {
    out << "  " << name << ": " << c.name() << " " << c.width() << "x" << c.height()
        << " intrinsics " << vec(c.intrinsics()) << " distortion " << vec(c.distortion());
    if (!topic.empty()) out << " (" << topic << ")";
    out << '\n';
  };
  cam("left (cam0)", *rig.left, rig.left_topic);
  cam("right (cam1)", *rig.right, rig.right_topic);
  const Eigen::IOFormat row(6, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]");
  const Eigen::Vector3d c_r = rig.T_cr_cl.inverse().translation();
  out << "  baseline: " << rig.baseline()
      << " m; right camera centre in the left frame: " << c_r.transpose().format(row)
      << " m; rotation " << Eigen::AngleAxisd(rig.T_cr_cl.linear()).angle() * 180.0 / M_PI
      << " deg\n";
  if (rig.has_imu_extrinsics) {
    out << "  T_b_cl (left camera in the IMU frame): translation "
        << rig.T_b_cl.translation().transpose().format(row) << " m, rotation "
        << Eigen::AngleAxisd(rig.T_b_cl.linear()).angle() * 180.0 / M_PI << " deg\n";
  } else {
    out << "  no camera-IMU extrinsics (camera-only calibration): body frame = left camera\n";
  }
  out << "  time offset (t_imu = t_cam + offset): " << to_ms(rig.time_offset_ns) << " ms\n";
  if (rig.has_imu_noise) {
    out << "  IMU noise: acc " << rig.imu.acc_noise_density << " m/s^2/sqrt(Hz), acc walk "
        << rig.imu.acc_random_walk << ", gyro " << rig.imu.gyro_noise_density
        << " rad/s/sqrt(Hz), gyro walk " << rig.imu.gyro_random_walk << ", rate "
        << rig.imu.update_rate_hz << " Hz";
    if (!rig.imu_topic.empty()) out << " (" << rig.imu_topic << ")";
    out << '\n';
  } else {
    out << "  IMU noise: no imu.yaml found, defaults are used\n";
  }
}

}  // namespace

void add_config_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "config",
      "Validate a configuration file and print the effective configuration (built-in defaults "
      "overlaid with the file). Keys absent from the file keep their defaults; unknown keys, wrong "
      "types and out-of-range values are errors naming the key path (exit code 2). Without "
      "--config the built-in defaults are used: `aquaev config --print` prints exactly "
      "config/default.yaml (regenerate it with scripts/update-default-config.sh). See "
      "docs/configuration.md.");
  auto file = std::make_shared<std::string>();
  auto print = std::make_shared<bool>(false);
  auto desc = std::make_shared<bool>(false);
  auto calib = std::make_shared<std::string>();
  cmd->add_option("--config,-c", *file,
                  "YAML configuration file to validate and overlay on the defaults (comments "
                  "allowed; any subset of sections and keys)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--print,-p", *print,
                "Print the effective configuration as YAML (the default action without --config; "
                "the output is itself a valid --config file)");
  cmd->add_flag("--describe,-d", *desc,
                "List every option as a table: key path, type, effective value and allowed values");
  cmd->add_option("--calib", *calib,
                  "Also load and check a Kalibr calibration (camchain-imucam.yaml, or a folder "
                  "holding it and imu.yaml) and print what was loaded; see docs/calibration.md");
  cmd->footer(
      "Examples:\n"
      "  aquaev config --print                  # built-in defaults (= config/default.yaml)\n"
      "  aquaev config -c my.yaml               # validate my.yaml: prints 'my.yaml: valid'\n"
      "  aquaev config -c my.yaml --print       # effective values after overlaying my.yaml\n"
      "  aquaev config --describe               # every option with its type and range\n"
      "  aquaev config --calib calib/           # check a Kalibr calibration folder\n"
      "Exit codes: 0 valid, 2 invalid file or command line.");
  cmd->callback([file, print, desc, calib] {
    pipeline::Config config;
    if (!file->empty()) io::load_yaml_file(*file, config);
    if (!calib->empty()) print_rig(std::cout, *calib, io::load_kalibr(*calib));
    if (*desc) describe(std::cout, config);
    if (*print || (file->empty() && !*desc && calib->empty())) {
      params::print_yaml(std::cout, config);
    } else if (!file->empty()) {
      std::cout << *file << ": valid\n";
    }
  });
}

}  // namespace aquaev::app
