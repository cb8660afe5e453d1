#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/kalibr.hpp"

namespace aquaev {
namespace {

namespace fs = std::filesystem;

const std::string kDir = std::string(AQUAEV_SOURCE_DIR) + "/tests/data/calib/davis346_stereo";
const std::string kChain = kDir + "/camchain-imucam.yaml";
const std::string kImu = kDir + "/imu.yaml";

// The fixture's matrices as printed in the file.
Eigen::Isometry3d fixture_T_cam0_imu() {
  Eigen::Matrix4d M;
  M << 0.99998396, -0.00315841, -0.00470108, 0.00082000, 0.00312469, 0.99996946, -0.00716315,
      -0.00157000, 0.00472356, 0.00714835, 0.99996329, -0.01386000, 0, 0, 0, 1;
  return Eigen::Isometry3d(M);
}
Eigen::Isometry3d fixture_T_cam1_imu() {
  Eigen::Matrix4d M;
  M << 0.99995296, -0.00889533, 0.00386610, -0.05900111, 0.00888800, 0.99995868, 0.00191009,
      -0.00127035, -0.00388293, -0.00187564, 0.99999070, -0.01443875, 0, 0, 0, 1;
  return Eigen::Isometry3d(M);
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A fresh scratch directory for one test.
fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(testing::TempDir()) / ("aquaev_kalibr_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string write(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path.string();
}

/// The fixture with one substring replaced (the substring must exist).
std::string fixture_with(const std::string& from, const std::string& to) {
  std::string t = read(kChain);
  const auto at = t.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) t.replace(at, from.size(), to);
  return t;
}

/// The message of the InputError that loading `camchain_text` throws ("" when none).
std::string load_error(const std::string& name, const std::string& camchain_text) {
  const auto file = write(scratch(name) / "camchain-imucam.yaml", camchain_text);
  try {
    io::load_kalibr(file);
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file), std::string::npos) << "message should name the file: " << msg;
    return msg;
  }
  return "";
}

TEST(Kalibr, LoadsDavis346StereoFixture) {
  const StereoRig rig = io::load_kalibr(kChain, kImu);
  ASSERT_TRUE(rig.left && rig.right);
  EXPECT_EQ(rig.left->name(), "pinhole-radtan");
  EXPECT_EQ(rig.left->width(), 346);
  EXPECT_EQ(rig.left->height(), 260);
  EXPECT_EQ(rig.left->intrinsics(), (std::vector<double>{254.37, 254.12, 171.48, 127.93}));
  EXPECT_EQ(rig.left->distortion(), (std::vector<double>{-0.3614, 0.1427, 0.00052, -0.00031}));
  EXPECT_EQ(rig.right->intrinsics(), (std::vector<double>{252.91, 252.77, 175.06, 130.42}));
  EXPECT_EQ(rig.left_topic, "/davis/left/image_raw");
  EXPECT_EQ(rig.right_topic, "/davis/right/image_raw");
  EXPECT_EQ(rig.imu_topic, "/davis/left/imu");
  EXPECT_EQ(rig.time_offset_ns, 2'431'700);  // cam0's timeshift_cam_imu, 0.0024317 s
  EXPECT_TRUE(rig.has_imu_extrinsics);
  EXPECT_TRUE(rig.has_imu_noise);
  EXPECT_DOUBLE_EQ(rig.imu.acc_noise_density, 1.92e-3);
  EXPECT_DOUBLE_EQ(rig.imu.acc_random_walk, 2.71e-4);
  EXPECT_DOUBLE_EQ(rig.imu.gyro_noise_density, 1.73e-4);
  EXPECT_DOUBLE_EQ(rig.imu.gyro_random_walk, 1.84e-5);
  EXPECT_DOUBLE_EQ(rig.imu.update_rate_hz, 1000.0);
  EXPECT_NEAR(rig.baseline(), 0.0597, 1e-4);
  // Rotations are exactly orthonormal after loading.
  EXPECT_LT(
      (rig.T_b_cl.linear().transpose() * rig.T_b_cl.linear() - Eigen::Matrix3d::Identity()).norm(),
      1e-14);
}

TEST(Kalibr, DirectionsMapPointsConsistently) {
  const StereoRig rig = io::load_kalibr(kChain, kImu);
  // T_b_cl is the inverse of cam0.T_cam_imu: an IMU point seen by cam0 maps back to itself.
  const Eigen::Vector3d p_b(0.4, -0.3, 2.5);
  const Eigen::Vector3d p_cl = fixture_T_cam0_imu() * p_b;
  const Eigen::Vector3d p_cr = fixture_T_cam1_imu() * p_b;
  EXPECT_LT((rig.T_b_cl * p_cl - p_b).norm(), 1e-7);
  // T_cr_cl (= cam1.T_cn_cnm1) takes the left camera's view of the point to the right camera's,
  // within the file's 8-digit print precision.
  EXPECT_LT((rig.T_cr_cl * p_cl - p_cr).norm(), 1e-6);
  EXPECT_LT((rig.T_b_cr() * p_cr - p_b).norm(), 1e-6);
  // The right camera sits ~6 cm along +x of the left camera (its centre in the left frame).
  const Eigen::Vector3d c_r_in_l = rig.T_cr_cl.inverse().translation();
  EXPECT_NEAR(c_r_in_l.x(), 0.0597, 5e-4);
  EXPECT_LT(std::abs(c_r_in_l.y()) + std::abs(c_r_in_l.z()), 0.002);
  // Disparity u_l - u_r shrinks with depth (~ f b / z): 1 m vs 5 m straight ahead of the left
  // camera differ by ~ 254 px * 0.06 m * (1 - 1/5) ~ 12 px. An inverted T_cr_cl flips the sign.
  const auto disparity = [&](double z) {
    Eigen::Vector2d ul, ur;
    EXPECT_TRUE(rig.left->project({0, 0, z}, ul));
    EXPECT_TRUE(rig.right->project(rig.T_cr_cl * Eigen::Vector3d(0, 0, z), ur));
    return ul.x() - ur.x();
  };
  EXPECT_NEAR(disparity(1.0) - disparity(5.0), 254.4 * 0.0597 * 0.8, 1.5);
}

TEST(Kalibr, DirectoryOverloadFindsFiles) {
  const StereoRig a = io::load_kalibr(kChain, kImu);
  const StereoRig b = io::load_kalibr(kDir);
  const StereoRig c = io::load_kalibr_dir(kDir);
  for (const auto* r : {&b, &c}) {
    EXPECT_EQ(r->left->intrinsics(), a.left->intrinsics());
    EXPECT_TRUE(r->T_cr_cl.isApprox(a.T_cr_cl, 1e-15));
    EXPECT_EQ(r->imu, a.imu);
    EXPECT_TRUE(r->has_imu_noise);
  }
  // Kalibr's own output names: <bag>-camchain-imucam.yaml and <bag>-imu.yaml.
  const auto dir = scratch("prefixed");
  write(dir / "pool-camchain-imucam.yaml", read(kChain));
  write(dir / "pool-camchain.yaml", read(kChain));  // the camera-only result is ignored then
  write(dir / "pool-imu.yaml", read(kImu));
  const StereoRig d = io::load_kalibr(dir.string());
  EXPECT_EQ(d.right->intrinsics(), a.right->intrinsics());
  EXPECT_EQ(d.imu, a.imu);
  // Without an IMU file the rig keeps default noise and says so.
  const auto no_imu = scratch("no_imu");
  write(no_imu / "camchain-imucam.yaml", read(kChain));
  const StereoRig e = io::load_kalibr(no_imu.string());
  EXPECT_FALSE(e.has_imu_noise);
  EXPECT_EQ(e.imu, ImuNoise{});
}

TEST(Kalibr, DirectoryErrorsAreClear) {
  const auto empty = scratch("empty");
  try {
    io::load_kalibr(empty.string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no Kalibr calibration found"), std::string::npos);
  }
  const auto two = scratch("two");
  write(two / "a-camchain-imucam.yaml", read(kChain));
  write(two / "b-camchain-imucam.yaml", read(kChain));
  try {
    io::load_kalibr(two.string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("several camchain files"), std::string::npos);
  }
  EXPECT_THROW(io::load_kalibr_dir((empty / "nope").string()), InputError);
}

TEST(Kalibr, WriteReadRoundTrip) {
  const StereoRig a = io::load_kalibr(kChain, kImu);
  const auto dir = scratch("roundtrip");
  io::write_kalibr_camchain((dir / "camchain-imucam.yaml").string(), a);
  io::write_kalibr_imu((dir / "imu.yaml").string(), a.imu, a.imu_topic);
  const StereoRig b = io::load_kalibr(dir.string());
  EXPECT_EQ(b.left->intrinsics(), a.left->intrinsics());
  EXPECT_EQ(b.left->distortion(), a.left->distortion());
  EXPECT_EQ(b.right->intrinsics(), a.right->intrinsics());
  EXPECT_EQ(b.right->distortion(), a.right->distortion());
  EXPECT_EQ(b.left->width(), 346);
  EXPECT_TRUE(b.T_b_cl.isApprox(a.T_b_cl, 1e-14));
  EXPECT_TRUE(b.T_cr_cl.isApprox(a.T_cr_cl, 1e-14));
  EXPECT_EQ(b.time_offset_ns, a.time_offset_ns);
  EXPECT_EQ(b.imu, a.imu);
  EXPECT_EQ(b.left_topic, a.left_topic);
  EXPECT_EQ(b.imu_topic, a.imu_topic);
}

TEST(Kalibr, WriteReadRoundTripEquidistantRig) {
  StereoRig a;
  a.left = std::make_shared<PinholeEquidistant>(
      346, 260, 201.6, 201.1, 172.8, 129.3, std::vector<double>{-0.0213, 0.0046, -0.0031, 7e-4});
  a.right = std::make_shared<PinholeEquidistant>(
      346, 260, 202.4, 202.0, 170.2, 131.0, std::vector<double>{-0.019, 0.0039, -0.0027, 6e-4});
  a.T_b_cl = Eigen::Translation3d(0.011, -0.004, 0.021) *
             Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d(0.2, 0.1, 1).normalized());
  a.T_cr_cl = Eigen::Translation3d(-0.1, 0.001, -0.002) *
              Eigen::AngleAxisd(0.02, Eigen::Vector3d(1, 2, 3).normalized());
  a.time_offset_ns = -1'234'567;
  a.imu.update_rate_hz = 200.0;
  a.imu.gyro_random_walk = 1e-5;  // printed as 1.0e-05 so that PyYAML also reads a float
  a.left_topic = "/cam0/events";
  const auto dir = scratch("equi");
  const auto chain = (dir / "rig-camchain-imucam.yaml").string();
  const auto imu = (dir / "rig-imu.yaml").string();
  io::write_kalibr_camchain(chain, a);
  io::write_kalibr_imu(imu, a.imu, "/imu0");
  const StereoRig b = io::load_kalibr(chain, imu);
  EXPECT_EQ(b.left->name(), "pinhole-equi");
  EXPECT_EQ(b.right->distortion(), a.right->distortion());
  EXPECT_TRUE(b.T_b_cl.isApprox(a.T_b_cl, 1e-14));
  EXPECT_TRUE(b.T_cr_cl.isApprox(a.T_cr_cl, 1e-14));
  EXPECT_EQ(b.time_offset_ns, a.time_offset_ns);
  EXPECT_EQ(b.imu, a.imu);
  EXPECT_EQ(b.imu_topic, "/imu0");
  EXPECT_EQ(b.right_topic, "");
  // Every number in scientific notation carries a dot (YAML 1.1 floats).
  const std::regex bare_exp(R"((^|[^0-9.])[0-9]+e[-+]?[0-9]+)");
  EXPECT_FALSE(std::regex_search(read(imu), bare_exp)) << read(imu);
  EXPECT_FALSE(std::regex_search(read(chain), bare_exp)) << read(chain);
}

TEST(Kalibr, MissingFilesAndCameras) {
  try {
    io::load_kalibr(kDir + "/does-not-exist.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does-not-exist.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos);
  }
  EXPECT_THROW(io::load_kalibr(kChain, kDir + "/no-imu.yaml"), InputError);
  const std::string text = read(kChain);
  const auto mono = text.substr(0, text.find("cam1:"));
  const auto msg = load_error("mono", mono);
  EXPECT_NE(msg.find("cam1: calibration has no cam1; stereo needs cam0 and cam1"),
            std::string::npos)
      << msg;
  EXPECT_NE(load_error("notyaml", "cam0: [1, 2\n").find("not valid YAML"), std::string::npos);
}

TEST(Kalibr, BadValuesNameFileAndKey) {
  struct Case {
    const char* from;
    const char* to;
    const char* expect;
  };
  const Case cases[] = {
      {"camera_model: pinhole\n  distortion_coeffs: [-0.3552",
       "camera_model: omni\n  "
       "distortion_coeffs: [-0.3552",
       "cam1.camera_model: unsupported camera model 'omni'"},
      {"distortion_model: radtan\n  intrinsics: [254.37",
       "distortion_model: fov\n  intrinsics: "
       "[254.37",
       "cam0.distortion_model: unsupported distortion model 'fov'"},
      {"intrinsics: [254.37, 254.12, 171.48, 127.93]", "intrinsics: [254.37, 254.12, 171.48]",
       "cam0.intrinsics: expected 4 numbers [fu, fv, pu, pv], got 3"},
      {"intrinsics: [254.37, 254.12, 171.48, 127.93]", "intrinsics: [254.37, abc, 171.48, 127.93]",
       "cam0.intrinsics[1]: expected a number, got \"abc\""},
      {"intrinsics: [254.37, 254.12, 171.48, 127.93]", "intrinsics: [-254.37, 254.12, 171.48, 1]",
       "cam0: pinhole-radtan: focal lengths must be positive"},
      {"distortion_coeffs: [-0.3614, 0.1427, 0.00052, -0.00031]",
       "distortion_coeffs: [-0.3614, 0.1427, 0.00052]",
       "cam0.distortion_coeffs: expected 4 to 5 numbers"},
      {"resolution: [346, 260]\n  rostopic: /davis/right",
       "resolution: [346]\n  rostopic: "
       "/davis/right",
       "cam1.resolution: expected 2 numbers [width, height], got 1"},
      {"  - [0.99998396, -0.00315841, -0.00470108, 0.00082000]",
       "  - [0.9, -0.00315841, -0.00470108, 0.00082000]",
       "cam0.T_cam_imu: rotation block is not a rotation"},
      {"  - [0.00472356, 0.00714835, 0.99996329, -0.01386000]",
       "  - [0.00472356, 0.00714835, 0.99996329]", "cam0.T_cam_imu[2]: expected 4 numbers"},
      {"  - [0.99994685, -0.00579821, 0.00852571, -0.05971200]",
       "  - [0.99994685, -0.00579821, 0.00852571, 0.05971200]",
       "cam1.T_cn_cnm1: disagrees with cam1.T_cam_imu * inverse(cam0.T_cam_imu)"},
      {"cam0:\n  T_cam_imu:", "cam0:\n  T_cam_imu_typo:", "cam0.T_cam_imu: missing"},
      {"resolution: [346, 260]\n  rostopic: /davis/right", "rostopic: /davis/right",
       "cam1.resolution: missing (expected a list [width, height])"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const auto msg = load_error("bad" + std::to_string(i++), fixture_with(c.from, c.to));
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "got: " << msg;
  }
}

TEST(Kalibr, InvertedStereoExtrinsicIsRejected) {
  // A T_cn_cnm1 given in the wrong direction (cam1 -> cam0) disagrees with the IMU chain.
  const StereoRig rig = io::load_kalibr(kChain);
  StereoRig wrong = rig;
  wrong.T_cr_cl = rig.T_cr_cl.inverse();
  const auto dir = scratch("inverted");
  io::write_kalibr_camchain((dir / "good.yaml").string(), rig);
  std::string text = read((dir / "good.yaml").string());
  // Swap in the T_cn_cnm1 block of the wrong rig while keeping both T_cam_imu of the right one.
  io::write_kalibr_camchain((dir / "wrong.yaml").string(), wrong);
  const std::string wrong_text = read((dir / "wrong.yaml").string());
  const auto block = [](const std::string& t) {
    const auto b = t.find("  T_cn_cnm1:");
    return std::make_pair(b, t.find("  cam_overlaps", b) - b);
  };
  const auto [gb, gn] = block(text);
  const auto [wb, wn] = block(wrong_text);
  text.replace(gb, gn, wrong_text.substr(wb, wn));
  const auto msg = load_error("inverted_file", text);
  EXPECT_NE(msg.find("T_cn_cnm1 must map cam0 points into cam1"), std::string::npos) << msg;
}

/// Removes the first 4x4 matrix block "  <key>:" (header and four rows) from a camchain text.
std::string without_matrix(std::string text, const std::string& key) {
  const auto b = text.find("  " + key + ":\n");
  EXPECT_NE(b, std::string::npos) << key;
  if (b == std::string::npos) return text;
  auto e = b;
  for (int line = 0; line < 5; ++line) e = text.find('\n', e) + 1;
  return text.erase(b, e - b);
}

TEST(Kalibr, StereoFromEitherExtrinsic) {
  // Only T_cam_imu for both cameras: T_cr_cl = T_cam1_imu * inverse(T_cam0_imu).
  const auto f1 = write(scratch("imu_only") / "c.yaml", without_matrix(read(kChain), "T_cn_cnm1"));
  const StereoRig a = io::load_kalibr(f1);
  EXPECT_TRUE(a.T_cr_cl.isApprox(fixture_T_cam1_imu() * fixture_T_cam0_imu().inverse(), 1e-6));
  // A camera-only camchain (no T_cam_imu): identity body frame, flagged as such.
  const std::string cams = without_matrix(without_matrix(read(kChain), "T_cam_imu"), "T_cam_imu");
  const auto f2 = write(scratch("cams_only") / "camchain.yaml", cams);
  const StereoRig c = io::load_kalibr(f2);
  EXPECT_FALSE(c.has_imu_extrinsics);
  EXPECT_TRUE(c.T_b_cl.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_NEAR(c.baseline(), 0.0597, 1e-4);
  // Neither: an error.
  EXPECT_NE(load_error("none", without_matrix(cams, "T_cn_cnm1")).find("cam1.T_cn_cnm1: missing"),
            std::string::npos);
  // cam1.T_cam_imu without cam0.T_cam_imu: an error.
  EXPECT_NE(load_error("half", without_matrix(read(kChain), "T_cam_imu")).find("cam0.T_cam_imu"),
            std::string::npos);
}

TEST(Kalibr, ImuFileForms) {
  std::string topic;
  const ImuNoise flat = io::load_kalibr_imu(kImu, &topic);
  EXPECT_EQ(topic, "/davis/left/imu");
  // Kalibr's result file nests the same keys under imu0.
  std::string nested = "imu0:\n";
  std::istringstream lines(read(kImu));
  for (std::string line; std::getline(lines, line);) nested += "  " + line + "\n";
  const auto dir = scratch("imu_forms");
  EXPECT_EQ(io::load_kalibr_imu(write(dir / "nested.yaml", nested)), flat);
  try {
    io::load_kalibr_imu(write(dir / "neg.yaml", "accelerometer_noise_density: -1\n"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("accelerometer_noise_density: expected a positive"),
              std::string::npos)
        << e.what();
  }
  try {
    io::load_kalibr_imu(write(dir / "partial.yaml", "accelerometer_noise_density: 0.01\n"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("partial.yaml: accelerometer_random_walk"),
              std::string::npos)
        << e.what();
  }
}

TEST(Kalibr, WriteToUnwritablePathIsInputError) {
  const StereoRig rig = io::load_kalibr(kChain);
  EXPECT_THROW(io::write_kalibr_camchain("/nonexistent-dir/x.yaml", rig), InputError);
  EXPECT_THROW(io::write_kalibr_imu("/nonexistent-dir/imu.yaml", rig.imu, ""), InputError);
  EXPECT_THROW(io::write_kalibr_camchain((scratch("empty_rig") / "x.yaml").string(), StereoRig{}),
               InputError);
}

}  // namespace
}  // namespace aquaev
