/// Event Camera Dataset folders: exact time parsing, IMU/ground truth, stereo sub-folders, errors.

#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "aquaev/io/ecd.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

void write_events(const std::filesystem::path& file, int n, int x0) {
  std::ofstream f(file);
  f << "# t x y p\n";
  for (int i = 0; i < n; ++i) {
    // 1468939993.000000001 + i * 0.000100003 s (nanosecond digits must survive)
    const long long ns = 1 + 100003LL * i;
    f << fmt::format("1468939993.{:09d} {} {} {}\n", ns, x0 + i % 200, i % 180, i % 2);
  }
}

TEST(EcdSource, MonocularWithImuAndGroundTruth) {
  test::TempDir dir;
  write_events(dir.path() / "events.txt", 1000, 0);
  {
    std::ofstream f(dir.path() / "imu.txt");
    for (int i = 0; i < 100; ++i)
      f << fmt::format("1468939993.{:09d} 0.1 0.2 9.8 0.01 0.02 0.03\n", i * 1'000'000);
    std::ofstream g(dir.path() / "groundtruth.txt");
    for (int i = 0; i < 20; ++i)
      g << fmt::format("1468939993.{:09d} 1 2 3 0 0 0 1\n", i * 5'000'000 + 7);
  }
  SourceOptions o;
  o.packet_rate_hz = 100.0;
  auto src = open_event_source(dir.path().string(), o);
  EXPECT_EQ(src->info().format, "ecd");
  EXPECT_FALSE(src->info().has_right);
  EXPECT_TRUE(src->info().has_imu);
  EXPECT_TRUE(src->info().has_ground_truth);
  EXPECT_NE(src->info().summary.find("monocular"), std::string::npos);
  std::size_t events = 0, imu = 0, gt = 0;
  TimeNs first = -1;
  while (auto p = src->next()) {
    if (first < 0 && !p->left.empty()) first = p->left.front().t_ns;
    events += p->left.size();
    imu += p->imu.size();
    gt += p->ground_truth.size();
    for (const auto& s : p->imu) EXPECT_LE(s.t_ns, p->t_ref_ns);
  }
  EXPECT_EQ(first, 1'468'939'993'000'000'001);
  EXPECT_EQ(events, 1000u);
  EXPECT_EQ(imu, 100u);  // all IMU samples lie before the last event (0.0999 s)
  EXPECT_EQ(gt, 20u);

  const InputSummary s = inspect_input(dir.path().string());
  EXPECT_EQ(s.format, "ecd");
  ASSERT_EQ(s.topics.size(), 3u);
  EXPECT_EQ(s.topics[0].events, 1000u);
  EXPECT_EQ(s.topics[0].on, 500u);
  EXPECT_EQ(s.topics[0].t_event_last_ns, 1'468'939'993'000'000'001 + 100003LL * 999);
}

TEST(EcdSource, StereoFolders) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.path() / "left");
  std::filesystem::create_directories(dir.path() / "right");
  write_events(dir.path() / "left" / "events.txt", 500, 0);
  write_events(dir.path() / "right" / "events.txt", 400, 10);
  auto src = open_event_source(dir.path().string(), SourceOptions{});
  EXPECT_TRUE(src->info().has_right);
  std::size_t l = 0, r = 0;
  while (auto p = src->next()) {
    l += p->left.size();
    r += p->right.size();
  }
  EXPECT_EQ(l, 500u);
  EXPECT_EQ(r, 400u);
}

TEST(EcdSource, MalformedLineNamesFileAndLine) {
  test::TempDir dir;
  {
    std::ofstream f(dir.path() / "events.txt");
    f << "0.001 1 2 1\n0.002 1 x 1\n";
  }
  auto src = open_event_source(dir.path().string(), SourceOptions{});
  try {
    while (src->next()) {
    }
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("events.txt:2"), std::string::npos) << e.what();
  }
}

/// The first 33 bytes of a PNG: signature and IHDR (width, height, 8-bit grey).
void write_png_header(const std::filesystem::path& file, std::uint32_t w, std::uint32_t h) {
  std::ofstream f(file, std::ios::binary);
  const unsigned char sig[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13};
  f.write(reinterpret_cast<const char*>(sig), sizeof sig);
  f << "IHDR";
  for (std::uint32_t v : {w, h}) {
    const char be[] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                       static_cast<char>(v >> 8), static_cast<char>(v)};
    f.write(be, 4);
  }
  const char rest[] = {8, 0, 0, 0, 0, 0, 0, 0, 0};  // depth, colour, methods, CRC (not checked)
  f.write(rest, sizeof rest);
}

TEST(EcdSource, InfoHasTimeSpanAndSensorSizeFromFrames) {
  test::TempDir dir;
  write_events(dir.path() / "events.txt", 3000, 0);  // > 64 kB: the tail is read separately
  { std::ofstream(dir.path() / "events.txt", std::ios::app) << "1468939993.400000000 300 5 1\n\n"; }
  std::filesystem::create_directories(dir.path() / "images");
  write_png_header(dir.path() / "images" / "frame_00000000.png", 240, 180);
  {
    std::ofstream(dir.path() / "images.txt") << "1468939993.000000000 images/frame_00000000.png\n";
  }
  auto src = open_event_source(dir.path().string(), SourceOptions{});
  const SourceInfo info = src->info();
  EXPECT_EQ(info.width, 240);
  EXPECT_EQ(info.height, 180);
  EXPECT_EQ(info.t_begin_ns, 1'468'939'993'000'000'001);
  EXPECT_EQ(info.t_end_ns, 1'468'939'993'400'000'000);
  EXPECT_NE(info.summary.find("240x180"), std::string::npos) << info.summary;
  std::size_t n = 0;
  while (auto p = src->next()) n += p->left.size();
  EXPECT_EQ(n, 3000u);  // the event at x = 300 lies outside 240x180
  EXPECT_EQ(src->stats().dropped_out_of_bounds, 1u);

  // Without frame images the size is unknown, the span is still known.
  std::filesystem::remove_all(dir.path() / "images");
  std::filesystem::remove(dir.path() / "images.txt");
  auto bare = open_event_source(dir.path().string(), SourceOptions{});
  EXPECT_EQ(bare->info().width, 0);
  EXPECT_EQ(bare->info().t_end_ns, 1'468'939'993'400'000'000);
  EXPECT_NE(bare->info().summary.find("size unknown"), std::string::npos);
}

TEST(EventSourceFactory, SniffsAndRejects) {
  test::TempDir dir;
  EXPECT_THROW(detect_format(dir.path().string()), InputError);  // empty folder
  {
    std::ofstream(dir.file("junk.bin")) << "hello";
    std::ofstream(dir.file("old.bag")) << "#ROSBAG V1.2\n";
    std::ofstream(dir.file("x.h5"), std::ios::binary) << "\x89HDF\r\n\x1a\n";
  }
  EXPECT_THROW(detect_format(dir.file("junk.bin")), InputError);
  EXPECT_THROW(detect_format(dir.file("old.bag")), InputError);
  EXPECT_THROW(detect_format(dir.file("missing")), InputError);
  EXPECT_EQ(detect_format(dir.file("x.h5")), "hdf5");
  write_events(dir.path() / "events.txt", 3, 0);
  EXPECT_EQ(detect_format(dir.path().string()), "ecd");
  SourceOptions o;
  o.format = "ecd";
  EXPECT_NO_THROW(open_event_source(dir.path().string(), o));
}

}  // namespace
}  // namespace aquaev::io

namespace aquaev::io {
namespace {

TEST(EcdCalibration, ReadsPinholeRadtan) {
  test::TempDir dir;
  std::ofstream(dir.file("calib.txt")) << "199.092366542 198.82882047 132.192071378 110.712660011 "
                                          "-0.368436311798 0.150947243557 -0.000296130534385 "
                                          "-0.000759431726241 0.0\n";
  const PinholeRadtan cam = read_ecd_calibration(dir.file("calib.txt"));
  EXPECT_EQ(cam.width(), 240);
  EXPECT_EQ(cam.height(), 180);
  Eigen::Vector2d uv;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0, 0, 1), uv));
  EXPECT_NEAR(uv.x(), 132.192071378, 1e-9);  // the principal point
  EXPECT_NEAR(uv.y(), 110.712660011, 1e-9);
  std::ofstream(dir.file("bad.txt")) << "1 2 3\n";
  EXPECT_THROW(read_ecd_calibration(dir.file("bad.txt")), InputError);
  EXPECT_THROW(read_ecd_calibration(dir.file("missing.txt")), InputError);
}

}  // namespace
}  // namespace aquaev::io
