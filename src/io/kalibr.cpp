#include "aquaev/io/kalibr.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include <Eigen/SVD>
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"

namespace aquaev::io {

namespace {

namespace fs = std::filesystem;

/// A parsed YAML file and the file name every message starts with.
struct Doc {
  std::string file;
  YAML::Node root;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(fmt::format("{}: {}: {}", file, key, what));
  }
};

Doc parse(const std::string& path, const char* what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(fmt::format("{} file '{}' not found", what, path));
  if (fs::is_directory(path, ec)) {
    throw InputError(fmt::format("{} file '{}' is a directory", what, path));
  }
  Doc d{path, {}};
  try {
    d.root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}: not valid YAML: {}", path, e.what()));
  }
  if (!d.root.IsMap()) throw InputError(fmt::format("{}: expected a map at the top level", path));
  return d;
}

std::string show(const YAML::Node& n) {
  if (!n) return "nothing";
  if (n.IsScalar()) return fmt::format("\"{}\"", n.Scalar());
  if (n.IsSequence()) return fmt::format("a list of {}", n.size());
  if (n.IsMap()) return "a map";
  return "null";
}

double as_number(const Doc& d, const std::string& key, const YAML::Node& n) {
  if (!n) d.fail(key, "missing (expected a number)");
  if (!n.IsScalar()) d.fail(key, "expected a number, got " + show(n));
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) d.fail(key, "expected a finite number, got " + show(n));
    return v;
  } catch (const YAML::Exception&) {
    d.fail(key, "expected a number, got " + show(n));
  }
}

std::vector<double> as_numbers(const Doc& d, const std::string& key, const YAML::Node& n,
                               std::size_t min_size, std::size_t max_size,
                               const std::string& layout) {
  if (!n) d.fail(key, fmt::format("missing (expected a list {})", layout));
  if (!n.IsSequence()) d.fail(key, fmt::format("expected a list {}, got {}", layout, show(n)));
  if (n.size() < min_size || n.size() > max_size) {
    d.fail(key, fmt::format("expected {} numbers {}, got {}",
                            min_size == max_size ? std::to_string(min_size)
                                                 : fmt::format("{} to {}", min_size, max_size),
                            layout, n.size()));
  }
  std::vector<double> v;
  for (std::size_t i = 0; i < n.size(); ++i) {
    v.push_back(as_number(d, fmt::format("{}[{}]", key, i), n[i]));
  }
  return v;
}

std::string as_string(const Doc& d, const std::string& key, const YAML::Node& n) {
  if (!n) d.fail(key, "missing (expected a string)");
  if (!n.IsScalar()) d.fail(key, "expected a string, got " + show(n));
  return n.Scalar();
}

/// A 4x4 rigid transform; the rotation must be orthonormal with det +1 (then re-projected onto
/// SO(3) to remove print rounding) and the last row [0 0 0 1].
Eigen::Isometry3d as_transform(const Doc& d, const std::string& key, const YAML::Node& n,
                               const KalibrTolerances& tol) {
  if (!n || !n.IsSequence() || n.size() != 4) {
    d.fail(key, "expected a 4x4 matrix (4 rows of 4 numbers), got " + show(n));
  }
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    const auto row = as_numbers(d, fmt::format("{}[{}]", key, r), n[r], 4, 4, "(a matrix row)");
    for (int c = 0; c < 4; ++c) M(r, c) = row[c];
  }
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    d.fail(key, "last row must be [0, 0, 0, 1]");
  }
  Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > tol.orthonormality || R.determinant() <= 0) {
    d.fail(key, fmt::format("rotation block is not a rotation (max |R^T R - I| = {:.3g}, det = "
                            "{:.6g}; tolerance {:.3g})",
                            err, R.determinant(), tol.orthonormality));
  }
  if (err > 1e-12) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = svd.matrixU() * svd.matrixV().transpose();
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

struct CamEntry {
  std::shared_ptr<const CameraModel> model;
  std::optional<Eigen::Isometry3d> T_cam_imu;
  std::optional<Eigen::Isometry3d> T_cn_cnm1;
  double timeshift_s = 0.0;
  std::string rostopic;
};

CamEntry read_camera(const Doc& d, const std::string& cam, const KalibrTolerances& tol) {
  const YAML::Node n = d.root[cam];
  if (!n.IsMap()) d.fail(cam, "expected a map of camera parameters, got " + show(n));
  const auto key = [&](const char* k) { return cam + "." + k; };
  CamEntry e;
  const std::string camera_model = as_string(d, key("camera_model"), n["camera_model"]);
  if (camera_model != "pinhole") {
    d.fail(key("camera_model"),
           fmt::format("unsupported camera model '{}' (supported: pinhole)", camera_model));
  }
  const auto intrinsics =
      as_numbers(d, key("intrinsics"), n["intrinsics"], 4, 4, "[fu, fv, pu, pv]");
  const auto resolution =
      as_numbers(d, key("resolution"), n["resolution"], 2, 2, "[width, height]");
  for (double r : resolution) {
    if (r < 1 || r != std::floor(r) || r > 1e5) {
      d.fail(key("resolution"), "expected two positive integers [width, height]");
    }
  }
  const std::string model = n["distortion_model"]
                                ? as_string(d, key("distortion_model"), n["distortion_model"])
                                : std::string("none");
  std::vector<double> coeffs;
  if (model == "radtan") {
    coeffs = as_numbers(d, key("distortion_coeffs"), n["distortion_coeffs"], 4, 5,
                        "[k1, k2, p1, p2] (or with k3)");
  } else if (model == "equidistant" || model == "equi") {
    coeffs =
        as_numbers(d, key("distortion_coeffs"), n["distortion_coeffs"], 4, 4, "[k1, k2, k3, k4]");
  } else if (model == "none") {
    if (n["distortion_coeffs"]) {
      coeffs = as_numbers(d, key("distortion_coeffs"), n["distortion_coeffs"], 0, 5, "");
    }
  } else {
    d.fail(key("distortion_model"),
           fmt::format("unsupported distortion model '{}' (supported: radtan, equidistant, none)",
                       model));
  }
  try {
    e.model = make_camera(model, static_cast<int>(resolution[0]), static_cast<int>(resolution[1]),
                          intrinsics, coeffs);
  } catch (const InputError& err) {
    d.fail(cam, err.what());
  }
  if (n["T_cam_imu"]) e.T_cam_imu = as_transform(d, key("T_cam_imu"), n["T_cam_imu"], tol);
  if (n["T_cn_cnm1"]) e.T_cn_cnm1 = as_transform(d, key("T_cn_cnm1"), n["T_cn_cnm1"], tol);
  if (n["timeshift_cam_imu"]) {
    e.timeshift_s = as_number(d, key("timeshift_cam_imu"), n["timeshift_cam_imu"]);
  }
  if (n["rostopic"]) e.rostopic = as_string(d, key("rostopic"), n["rostopic"]);
  return e;
}

/// Files in `dir` whose name satisfies `pred`, sorted.
template <class P>
std::vector<fs::path> files_where(const fs::path& dir, P pred) {
  std::vector<fs::path> r;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const auto name = entry.path().filename().string();
    const auto ext = entry.path().extension().string();
    if ((ext == ".yaml" || ext == ".yml") && pred(name)) r.push_back(entry.path());
  }
  std::sort(r.begin(), r.end());
  return r;
}

bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

std::string names(const std::vector<fs::path>& files) {
  std::string r;
  for (const auto& f : files) r += (r.empty() ? "" : ", ") + f.filename().string();
  return r;
}

/// A double that reads back bit-identical and is a float for every YAML parser (PyYAML needs a dot
/// in "1.0e-05").
std::string number(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".ni") != std::string::npos) return s;  // has a dot, or nan/inf
  const auto e = s.find('e');
  if (e == std::string::npos) return s + ".0";
  return s.insert(e, ".0");
}

void write_matrix(std::ostream& o, const char* key, const Eigen::Matrix4d& M) {
  o << "  " << key << ":\n";
  for (int r = 0; r < 4; ++r) {
    o << "  - [" << number(M(r, 0)) << ", " << number(M(r, 1)) << ", " << number(M(r, 2)) << ", "
      << number(M(r, 3)) << "]\n";
  }
}

void write_list(std::ostream& o, const char* key, const std::vector<double>& v) {
  o << "  " << key << ": [";
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << number(v[i]);
  o << "]\n";
}

std::string quoted(const std::string& s) {
  std::string r = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') r += '\\';
    r += c;
  }
  return r + "\"";
}

void write_camera(std::ostream& o, const char* name, const CameraModel& cam,
                  const Eigen::Isometry3d& T_cam_imu, const Eigen::Isometry3d* T_cn_cnm1,
                  int overlap, double timeshift_s, const std::string& rostopic) {
  o << name << ":\n";
  write_matrix(o, "T_cam_imu", T_cam_imu.matrix());
  if (T_cn_cnm1) write_matrix(o, "T_cn_cnm1", T_cn_cnm1->matrix());
  o << "  cam_overlaps: [" << overlap << "]\n";
  o << "  camera_model: pinhole\n";
  write_list(o, "distortion_coeffs", cam.distortion());
  o << "  distortion_model: " << cam.distortion_model() << "\n";
  write_list(o, "intrinsics", cam.intrinsics());
  o << "  resolution: [" << cam.width() << ", " << cam.height() << "]\n";
  if (!rostopic.empty()) o << "  rostopic: " << quoted(rostopic) << "\n";
  o << "  timeshift_cam_imu: " << number(timeshift_s) << "\n";
}

std::ofstream open_for_writing(const std::string& path) {
  std::ofstream o(path);
  if (!o) throw InputError(fmt::format("cannot write calibration file '{}'", path));
  return o;
}

}  // namespace

StereoRig load_kalibr(const std::string& camchain_or_dir, const std::string& imu_yaml,
                      const KalibrTolerances& tol) {
  std::error_code ec;
  if (fs::is_directory(camchain_or_dir, ec)) {
    StereoRig rig = load_kalibr_dir(camchain_or_dir, tol);
    if (!imu_yaml.empty()) {
      rig.imu = load_kalibr_imu(imu_yaml, &rig.imu_topic);
      rig.has_imu_noise = true;
    }
    return rig;
  }
  const Doc d = parse(camchain_or_dir, "calibration");
  if (!d.root["cam0"]) d.fail("cam0", "missing (a Kalibr camchain file starts with cam0)");
  if (!d.root["cam1"]) d.fail("cam1", "calibration has no cam1; stereo needs cam0 and cam1");
  const CamEntry c0 = read_camera(d, "cam0", tol);
  const CamEntry c1 = read_camera(d, "cam1", tol);

  StereoRig rig;
  rig.left = c0.model;
  rig.right = c1.model;
  rig.left_topic = c0.rostopic;
  rig.right_topic = c1.rostopic;
  rig.time_offset_ns = from_seconds(c0.timeshift_s);

  if (c0.T_cam_imu) {
    rig.T_b_cl = c0.T_cam_imu->inverse();
    rig.has_imu_extrinsics = true;
  } else if (c1.T_cam_imu) {
    d.fail("cam0.T_cam_imu", "missing while cam1.T_cam_imu is given");
  }
  if (c1.T_cn_cnm1) {
    rig.T_cr_cl = *c1.T_cn_cnm1;
    if (c0.T_cam_imu && c1.T_cam_imu) {
      // Both given: they must describe the same stereo extrinsics.
      const Eigen::Isometry3d T_from_imu = *c1.T_cam_imu * c0.T_cam_imu->inverse();
      const Eigen::Isometry3d D = T_from_imu.inverse() * rig.T_cr_cl;
      const double angle = Eigen::AngleAxisd(D.linear()).angle();
      const double dt = (T_from_imu.translation() - rig.T_cr_cl.translation()).norm();
      if (angle > tol.stereo_rotation_rad || dt > tol.stereo_translation_m) {
        d.fail(
            "cam1.T_cn_cnm1",
            fmt::format("disagrees with cam1.T_cam_imu * inverse(cam0.T_cam_imu) by {:.3g} rad "
                        "and {:.3g} m (tolerances {:.3g} rad, {:.3g} m); T_cn_cnm1 must map cam0 "
                        "points into cam1",
                        angle, dt, tol.stereo_rotation_rad, tol.stereo_translation_m));
      }
    }
  } else if (c0.T_cam_imu && c1.T_cam_imu) {
    rig.T_cr_cl = *c1.T_cam_imu * c0.T_cam_imu->inverse();
  } else {
    d.fail("cam1.T_cn_cnm1", "missing (needed, or both cam0.T_cam_imu and cam1.T_cam_imu)");
  }
  if (rig.baseline() <= 0.0) d.fail("cam1.T_cn_cnm1", "stereo baseline is zero");

  if (!imu_yaml.empty()) {
    rig.imu = load_kalibr_imu(imu_yaml, &rig.imu_topic);
    rig.has_imu_noise = true;
  }
  return rig;
}

StereoRig load_kalibr_dir(const std::string& directory, const KalibrTolerances& tol) {
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) {
    throw InputError(fmt::format("calibration directory '{}' not found", directory));
  }
  const fs::path dir(directory);
  std::vector<fs::path> chain;
  if (fs::is_regular_file(dir / "camchain-imucam.yaml", ec)) {
    chain = {dir / "camchain-imucam.yaml"};
  } else {
    chain = files_where(dir, [](const std::string& s) { return contains(s, "camchain-imucam"); });
    if (chain.empty()) {
      chain = files_where(dir, [](const std::string& s) { return contains(s, "camchain"); });
    }
  }
  if (chain.empty()) {
    throw InputError(fmt::format(
        "{}: no Kalibr calibration found (expected camchain-imucam.yaml or *camchain*.yaml)",
        directory));
  }
  if (chain.size() > 1) {
    throw InputError(fmt::format("{}: several camchain files ({}); pass one file explicitly",
                                 directory, names(chain)));
  }
  std::vector<fs::path> imu;
  if (fs::is_regular_file(dir / "imu.yaml", ec)) {
    imu = {dir / "imu.yaml"};
  } else {
    imu = files_where(dir, [](const std::string& s) {
      return contains(s, "imu") && !contains(s, "camchain") && !contains(s, "results");
    });
  }
  if (imu.size() > 1) {
    throw InputError(
        fmt::format("{}: several IMU files ({}); pass one file explicitly", directory, names(imu)));
  }
  return load_kalibr(chain.front().string(), imu.empty() ? std::string() : imu.front().string(),
                     tol);
}

ImuNoise load_kalibr_imu(const std::string& imu_yaml, std::string* rostopic) {
  Doc d = parse(imu_yaml, "IMU calibration");
  std::string prefix;
  if (!d.root["accelerometer_noise_density"] && d.root["imu0"].IsMap()) {
    d.root = d.root["imu0"];  // Kalibr's result file nests everything under imu0
    prefix = "imu0.";
  }
  const auto positive = [&](const char* key) {
    const double v = as_number(d, prefix + key, d.root[key]);
    if (!(v > 0)) d.fail(prefix + key, fmt::format("expected a positive number, got {}", v));
    return v;
  };
  ImuNoise n;
  n.acc_noise_density = positive("accelerometer_noise_density");
  n.acc_random_walk = positive("accelerometer_random_walk");
  n.gyro_noise_density = positive("gyroscope_noise_density");
  n.gyro_random_walk = positive("gyroscope_random_walk");
  n.update_rate_hz = positive("update_rate");
  if (rostopic && d.root["rostopic"])
    *rostopic = as_string(d, prefix + "rostopic", d.root["rostopic"]);
  return n;
}

void write_kalibr_camchain(const std::string& path, const StereoRig& rig) {
  if (!rig.left || !rig.right) {
    throw InputError(fmt::format("{}: cannot write a rig without two cameras", path));
  }
  auto o = open_for_writing(path);
  const double shift = to_seconds(rig.time_offset_ns);
  const Eigen::Isometry3d T_cl_b = rig.T_b_cl.inverse();
  const Eigen::Isometry3d T_cr_b = rig.T_cr_cl * T_cl_b;
  o << "# Kalibr camchain-imucam (written by AquaEV). T_cam_imu maps IMU points into the camera;\n"
       "# cam1.T_cn_cnm1 maps cam0 points into cam1; t_imu = t_cam + timeshift_cam_imu [s].\n";
  write_camera(o, "cam0", *rig.left, T_cl_b, nullptr, 1, shift, rig.left_topic);
  write_camera(o, "cam1", *rig.right, T_cr_b, &rig.T_cr_cl, 0, shift, rig.right_topic);
  if (!o) throw InputError(fmt::format("cannot write calibration file '{}'", path));
}

void write_kalibr_imu(const std::string& path, const ImuNoise& imu, const std::string& rostopic) {
  auto o = open_for_writing(path);
  o << "# Kalibr imu.yaml (written by AquaEV): continuous-time noise densities.\n"
    << "accelerometer_noise_density: " << number(imu.acc_noise_density) << "  # [m/s^2/sqrt(Hz)]\n"
    << "accelerometer_random_walk: " << number(imu.acc_random_walk) << "  # [m/s^3/sqrt(Hz)]\n"
    << "gyroscope_noise_density: " << number(imu.gyro_noise_density) << "  # [rad/s/sqrt(Hz)]\n"
    << "gyroscope_random_walk: " << number(imu.gyro_random_walk) << "  # [rad/s^2/sqrt(Hz)]\n"
    << "rostopic: " << quoted(rostopic) << "\n"
    << "update_rate: " << number(imu.update_rate_hz) << "  # [Hz]\n";
  if (!o) throw InputError(fmt::format("cannot write IMU calibration file '{}'", path));
}

}  // namespace aquaev::io
