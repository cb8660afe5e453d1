/// HDF5 inputs (DSEC with Blosc, TUM-VIE, MVSEC stereo) made by tests/scripts/make_h5.py (h5py).

#include <cstdio>
#include <filesystem>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "aquaev/core/time.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

constexpr int kN = 300'000;  // several read blocks (2^16 rows)

/// Runs make_h5.py; returns its exit code (3 = h5py or Blosc unavailable).
int make(const std::string& layout, const std::string& out, bool blosc, std::string* msg) {
  const std::string cmd =
      fmt::format("/usr/bin/python3 {}/tests/scripts/make_h5.py {} {} {} {} 2>&1",
                  AQUAEV_SOURCE_DIR, layout, out, kN, blosc ? "blosc" : "");
  std::FILE* f = ::popen(cmd.c_str(), "r");
  if (f == nullptr) return -1;
  char buf[512];
  while (std::fgets(buf, sizeof buf, f) != nullptr) *msg += buf;
  const int st = ::pclose(f);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

#define MAKE_OR_SKIP(layout, file, blosc)                                         \
  if (!AQUAEV_HAVE_HDF5) GTEST_SKIP() << "built without HDF5 support";            \
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no python3"; \
  {                                                                               \
    std::string msg;                                                              \
    const int rc = make(layout, file, blosc, &msg);                               \
    if (rc == 3) GTEST_SKIP() << msg;                                             \
    ASSERT_EQ(rc, 0) << msg;                                                      \
  }

Event expected(int i, TimeNs t0_ns, std::uint16_t dx = 0) {
  return Event{t0_ns + (1000 + 37LL * i) * 1000, static_cast<std::uint16_t>(i % 640 + dx),
               static_cast<std::uint16_t>((7 * i) % 480), i % 3 == 0};
}

EventArray read_left(const std::string& path, EventArray* right = nullptr) {
  SourceOptions o;
  auto src = open_event_source(path, o);
  EXPECT_EQ(src->info().format, "hdf5");
  EventArray all;
  while (auto p = src->next()) {
    all.insert(all.end(), p->left.begin(), p->left.end());
    if (right != nullptr) right->insert(right->end(), p->right.begin(), p->right.end());
  }
  return all;
}

TEST(Hdf5Source, DsecWithBlosc) {
  test::TempDir dir;
  const std::string f = dir.file("dsec.h5");
  MAKE_OR_SKIP("dsec", f, true);
  const EventArray ev = read_left(f);
  ASSERT_EQ(ev.size(), static_cast<std::size_t>(kN));
  const TimeNs t0 = 1'600'000'000'000'000LL * 1000;  // t_offset [us] -> ns
  for (int i : {0, 1, 65'535, 65'536, 262'143, 262'144, kN - 1})
    EXPECT_EQ(ev[static_cast<std::size_t>(i)], expected(i, t0)) << i;
  // info(): span of the events, sensor size from rectify_map.h5 beside the file
  auto src = open_event_source(f, SourceOptions{});
  EXPECT_EQ(src->info().t_begin_ns, expected(0, t0).t_ns);
  EXPECT_EQ(src->info().t_end_ns, expected(kN - 1, t0).t_ns);
  EXPECT_EQ(src->info().width, 640);
  EXPECT_EQ(src->info().height, 480);
  const InputSummary s = inspect_input(f);
  ASSERT_EQ(s.topics.size(), 1u);
  EXPECT_EQ(s.topics[0].type, "dsec/events");
  EXPECT_EQ(s.topics[0].events, static_cast<std::uint64_t>(kN));
  EXPECT_EQ(s.topics[0].on, static_cast<std::uint64_t>((kN + 2) / 3));
}

TEST(Hdf5Source, TumVie) {
  test::TempDir dir;
  const std::string f = dir.file("tumvie.h5");
  MAKE_OR_SKIP("tumvie", f, false);
  const EventArray ev = read_left(f);
  ASSERT_EQ(ev.size(), static_cast<std::size_t>(kN));
  EXPECT_EQ(ev.back(), expected(kN - 1, 0));
  auto src = open_event_source(f, SourceOptions{});
  EXPECT_EQ(src->info().t_begin_ns, expected(0, 0).t_ns);
  EXPECT_EQ(src->info().t_end_ns, expected(kN - 1, 0).t_ns);
  EXPECT_EQ(src->info().width, 0);  // TUM-VIE files do not state it
  EXPECT_NE(src->info().summary.find("size unknown"), std::string::npos) << src->info().summary;
}

TEST(Hdf5Source, DsecStereoFromTwoFiles) {
  test::TempDir dir;
  MAKE_OR_SKIP("tumvie", dir.file("left.h5"), false);
  MAKE_OR_SKIP("tumvie", dir.file("right.h5"), false);
  SourceOptions o;
  o.right_topic = "right.h5";  // relative to the left file's folder
  auto src = open_event_source(dir.file("left.h5"), o);
  EXPECT_TRUE(src->info().has_right);
  std::size_t l = 0, r = 0;
  while (auto p = src->next()) {
    l += p->left.size();
    r += p->right.size();
  }
  EXPECT_EQ(l, static_cast<std::size_t>(kN));
  EXPECT_EQ(r, static_cast<std::size_t>(kN));
}

TEST(Hdf5Source, MvsecStereo) {
  test::TempDir dir;
  const std::string f = dir.file("mvsec.h5");
  MAKE_OR_SKIP("mvsec", f, false);
  EventArray right;
  const EventArray left = read_left(f, &right);
  ASSERT_EQ(left.size(), static_cast<std::size_t>(kN));
  ASSERT_EQ(right.size(), static_cast<std::size_t>(kN));
  // MVSEC stores epoch seconds as float64: ~0.24 us resolution, so compare within 1 us.
  const Event e = expected(kN - 1, 0, 5);
  EXPECT_EQ(right.back().x, e.x);
  EXPECT_EQ(right.back().polarity, e.polarity);
  EXPECT_NEAR(static_cast<double>(right.back().t_ns - 1'500'000'000'000'000'000),
              static_cast<double>(e.t_ns), 1000.0);
}

/// MVSEC: IMU from davis/left/imu(_ts), ground truth from the sibling X_gt.hdf5 (pose by
/// default, odometry on request), sensor size from davis/left/image_raw.
TEST(Hdf5Source, MvsecImuGroundTruthAndInfo) {
  test::TempDir dir;
  const std::string f = dir.file("seq_data.hdf5");
  MAKE_OR_SKIP("mvsec", f, false);
  const int imu_n = (1000 + 37 * (kN - 1)) / 1000, pose_n = (1000 + 37 * (kN - 1)) / 10000;
  const auto imu_t = [](int k) { return from_seconds(1.5e9 + 0.001 + 0.001 * k); };
  const auto pose_t = [](int m) { return from_seconds(1.5e9 + 0.002 + 0.01 * m); };

  auto drain = [](EventSource& src, std::vector<ImuSample>& imu, std::vector<PoseStamped>& gt) {
    while (auto p = src.next()) {
      for (const auto& s : p->imu) {
        EXPECT_LE(s.t_ns, p->t_ref_ns);
        imu.push_back(s);
      }
      gt.insert(gt.end(), p->ground_truth.begin(), p->ground_truth.end());
    }
  };
  {
    auto src = open_event_source(f, SourceOptions{});
    const SourceInfo info = src->info();
    EXPECT_TRUE(info.has_right);
    EXPECT_TRUE(info.has_imu);
    EXPECT_TRUE(info.has_ground_truth);
    EXPECT_NE(info.gt_name.find("seq_gt.hdf5:davis/left/pose"), std::string::npos) << info.gt_name;
    EXPECT_EQ(info.width, 346);
    EXPECT_EQ(info.height, 260);
    EXPECT_EQ(info.t_begin_ns, from_seconds(1.5e9 + 1000 * 1e-6));
    EXPECT_EQ(info.t_end_ns, from_seconds(1.5e9 + (1000 + 37.0 * (kN - 1)) * 1e-6));
    std::vector<ImuSample> imu;
    std::vector<PoseStamped> gt;
    drain(*src, imu, gt);
    EXPECT_EQ(src->stats().imu_out_of_order, 0u);
    ASSERT_EQ(imu.size(), static_cast<std::size_t>(imu_n));  // all lie before the last event
    for (int k : {0, 500, imu_n - 1}) {
      const ImuSample& s = imu[static_cast<std::size_t>(k)];
      EXPECT_EQ(s.t_ns, imu_t(k));
      EXPECT_DOUBLE_EQ(s.acc.x(), 0.001 * k);
      EXPECT_DOUBLE_EQ(s.acc.z(), 9.81);
      EXPECT_DOUBLE_EQ(s.gyro.z(), 0.01);
      EXPECT_DOUBLE_EQ(s.gyro.x(), 0.0);
    }
    ASSERT_EQ(gt.size(), static_cast<std::size_t>(pose_n));
    const PoseStamped& p = gt[100];
    EXPECT_EQ(p.t_ns, pose_t(100));
    EXPECT_NEAR((p.p_w_b - Eigen::Vector3d(1.0, 0, 0)).norm(), 0.0, 1e-12);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()));
    EXPECT_NEAR(p.q_w_b.angularDistance(q), 0.0, 1e-9);
  }
  {
    SourceOptions o;
    o.gt_topic = "davis/left/odometry";
    auto src = open_event_source(f, o);
    std::vector<ImuSample> imu;
    std::vector<PoseStamped> gt;
    drain(*src, imu, gt);
    ASSERT_EQ(gt.size(), static_cast<std::size_t>(pose_n));
    EXPECT_NEAR((gt[100].p_w_b - Eigen::Vector3d(0, 1.0, 0)).norm(), 0.0, 1e-12);
  }
  {
    SourceOptions o;
    o.gt_topic = "none";
    o.imu_topic = "";
    auto src = open_event_source(f, o);
    EXPECT_FALSE(src->info().has_imu);
    EXPECT_FALSE(src->info().has_ground_truth);
    o.gt_topic = "davis/left/nothing";
    EXPECT_THROW(open_event_source(f, o), InputError);
  }
  // inspect lists the IMU and both pose streams after the two cameras
  const InputSummary sum = inspect_input(f);
  ASSERT_EQ(sum.topics.size(), 5u);
  EXPECT_EQ(sum.topics[2].type, "mvsec/imu");
  EXPECT_EQ(sum.topics[2].messages, static_cast<std::uint64_t>(imu_n));
  EXPECT_EQ(sum.topics[2].t_last_ns, imu_t(imu_n - 1));
  EXPECT_EQ(sum.topics[3].type, "mvsec/pose");
  EXPECT_EQ(sum.topics[4].messages, static_cast<std::uint64_t>(pose_n));
}

TEST(Hdf5Source, NotAnEventFileIsAnError) {
  test::TempDir dir;
  const std::string f = dir.file("other.h5");
  if (!AQUAEV_HAVE_HDF5) GTEST_SKIP() << "built without HDF5 support";
  std::string msg;
  const std::string cmd = fmt::format(
      "/usr/bin/python3 -c \"import h5py; h5py.File('{}', 'w').create_dataset('foo', data=[1])\" "
      "2>&1",
      f);
  if (std::system(cmd.c_str()) != 0) GTEST_SKIP() << "h5py unavailable";
  EXPECT_THROW(open_event_source(f, SourceOptions{}), InputError);
}

}  // namespace
}  // namespace aquaev::io
