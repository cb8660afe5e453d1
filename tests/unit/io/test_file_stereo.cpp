/// Stereo from two files (input.right_file with a time offset), an IMU from a CSV file
/// (input.imu_file) or from the left AEDAT4 file, a second event stream of one AEDAT4 file as
/// the right camera, and the errors around them.

#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "aquaev/io/event_source.hpp"

#include "aedat4_writer.hpp"
#include "evt_encode.hpp"
#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

struct Drained {
  EventArray left, right;
  std::vector<ImuSample> imu;
  std::uint64_t packets = 0;
  bool in_interval = true;  // every event and sample lies in its packet's (prev t_ref, t_ref]
  SourceStats stats;
  SourceInfo info;
};

Drained drain(const std::string& path, const SourceOptions& o) {
  Drained d;
  auto src = open_event_source(path, o);
  d.info = src->info();
  TimeNs prev = std::numeric_limits<TimeNs>::min();
  while (auto p = src->next()) {
    ++d.packets;
    for (const auto* v : {&p->left, &p->right}) {
      for (const Event& e : *v)
        d.in_interval = d.in_interval && e.t_ns > prev && e.t_ns <= p->t_ref_ns;
    }
    for (const ImuSample& s : p->imu) d.in_interval = d.in_interval && s.t_ns <= p->t_ref_ns;
    d.left.insert(d.left.end(), p->left.begin(), p->left.end());
    d.right.insert(d.right.end(), p->right.begin(), p->right.end());
    d.imu.insert(d.imu.end(), p->imu.begin(), p->imu.end());
    prev = p->t_ref_ns;
  }
  d.stats = src->stats();
  return d;
}

/// events[at, at + n) (clipped to the end).
EventArray slice(const EventArray& events, std::size_t at, std::size_t n) {
  const std::size_t end = std::min(at + n, events.size());
  return {events.begin() + static_cast<std::ptrdiff_t>(at),
          events.begin() + static_cast<std::ptrdiff_t>(end)};
}

constexpr TimeNs kOffsetNs = 5'000'000;  // the right camera's clock runs 5 ms behind

TEST(FileStereo, TwoRawFilesBecomeOneStereoRecordingWithTheOffsetApplied) {
  test::TempDir dir;
  const EventArray left = test::make_events(41, 30000, 640, 480, 10'000, 2e5);
  EventArray right_true = test::make_events(42, 30000, 640, 480, 10'000, 2e5);
  EventArray right_file = right_true;
  for (Event& e : right_file) e.t_ns -= kOffsetNs;
  test::write_raw(dir.file("left.raw"), {"format EVT3;height=480;width=640"},
                  test::encode_evt3(left, true));
  test::write_raw(dir.file("right.raw"), {"format EVT21;endianness=legacy;height=480;width=640"},
                  test::encode_evt21(right_file, true));
  SourceOptions o;
  o.right_file = "right.raw";  // relative: found beside the left file
  o.right_time_offset_ns = kOffsetNs;
  const Drained d = drain(dir.file("left.raw"), o);
  EXPECT_TRUE(d.info.has_right);
  EXPECT_FALSE(d.info.has_imu);
  EXPECT_NE(d.info.summary.find("shifted by 5000000 ns"), std::string::npos) << d.info.summary;
  EXPECT_EQ(d.left, left);
  EXPECT_EQ(d.right, right_true);
  EXPECT_TRUE(d.in_interval);
  EXPECT_EQ(d.stats.dropped_late_events, 0u);
  EXPECT_GT(d.packets, 5u);
}

TEST(FileStereo, AFarMisalignedRightFileIsPointedOutAndCannotGrowMemory) {
  test::TempDir dir;
  const EventArray left = test::make_events(43, 20000, 640, 480, 10'000'000);
  const EventArray right = test::make_events(44, 20000, 640, 480, 1000);  // ~10 s earlier
  test::write_raw(dir.file("l.raw"), {"format EVT3;height=480;width=640"},
                  test::encode_evt3(left, true));
  test::write_raw(dir.file("r.raw"), {"format EVT3;height=480;width=640"},
                  test::encode_evt3(right, true));
  SourceOptions o;
  o.right_file = dir.file("r.raw");
  const Drained d = drain(dir.file("l.raw"), o);
  EXPECT_NE(d.info.summary.find("before the left one"), std::string::npos) << d.info.summary;
  EXPECT_EQ(d.left.size(), left.size());
  // every right event arrives (earlier than the left's first) or is counted as late
  EXPECT_EQ(d.right.size() + d.stats.dropped_late_events, right.size());
}

void write_imu_csv(const std::string& path, TimeNs t0, int n, TimeNs dt) {
  std::ofstream out(path);
  out << "t_ns,ax,ay,az,gx,gy,gz\n";
  for (int i = 0; i < n; ++i) {
    out << fmt::format("{},0.1,-9.8,0.2,0.01,{},-0.03\n", t0 + i * dt, 0.001 * i);
  }
}

TEST(FileStereo, ImuFromACsvFile) {
  test::TempDir dir;
  const EventArray left = test::make_events(45, 20000, 640, 480, 10'000);
  test::write_raw(dir.file("l.raw"), {"format EVT3;height=480;width=640"},
                  test::encode_evt3(left, true));
  const int n = static_cast<int>((left.back().t_ns - left.front().t_ns) / 1'000'000) + 1;
  write_imu_csv(dir.file("imu.csv"), left.front().t_ns, n, 1'000'000);
  SourceOptions o;
  o.imu_file = dir.file("imu.csv");
  const Drained d = drain(dir.file("l.raw"), o);
  EXPECT_TRUE(d.info.has_imu);
  EXPECT_EQ(d.info.imu_name, dir.file("imu.csv"));
  EXPECT_EQ(d.left, left);
  ASSERT_EQ(d.imu.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(d.imu[3].t_ns, left.front().t_ns + 3'000'000);
  EXPECT_DOUBLE_EQ(d.imu[3].acc.y(), -9.8);
  EXPECT_DOUBLE_EQ(d.imu[3].gyro.y(), 0.003);
  EXPECT_TRUE(d.in_interval);
  EXPECT_EQ(d.stats.imu_samples, static_cast<std::uint64_t>(n));
}

TEST(FileStereo, ImuCsvWithAnotherHeaderOrABadLineIsAnError) {
  test::TempDir dir;
  test::write_raw(dir.file("l.raw"), {"format EVT3;height=480;width=640"},
                  test::encode_evt3(test::make_events(46, 100, 640, 480), true));
  {
    std::ofstream(dir.file("s.csv")) << "t_s,ax,ay,az,gx,gy,gz\n1.0,0,0,0,0,0,0\n";
    std::ofstream(dir.file("b.csv"))
        << "t_ns,ax,ay,az,gx,gy,gz\n1000,0,0,0,0,0,0\n2000,0,zero,0,0,0,0\n";
  }
  SourceOptions o;
  o.imu_file = dir.file("s.csv");
  try {
    open_event_source(dir.file("l.raw"), o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t_ns,ax,ay,az,gx,gy,gz"), std::string::npos) << e.what();
  }
  o.imu_file = dir.file("b.csv");
  try {
    auto src = open_event_source(dir.file("l.raw"), o);
    while (src->next()) {
    }
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.csv:3"), std::string::npos) << e.what();
  }
}

TEST(FileStereo, TwoAedat4FilesWithTheImuOfTheLeftOne) {
  test::TempDir dir;
  const std::vector<test::DvStream> streams = {{0, "EVTS", "events", 346, 260},
                                               {1, "IMUS", "imu", 0, 0}};
  const std::int64_t t0 = 1'600'000'000'000'000;
  const EventArray l = test::make_events(47, 20000, 346, 260, t0, 3e5);
  const EventArray r = test::make_events(48, 20000, 346, 260, t0, 3e5);
  test::Aedat4Builder bl(streams, test::Compress::kLz4), br(streams, test::Compress::kZstd);
  for (std::size_t at = 0; at < l.size(); at += 2000) {
    bl.events(0, slice(l, at, 2000));
    br.events(0, slice(r, at, 2000));
    test::DvImu s;
    s.t_us = l[at].t_ns / 1000;
    s.acc_g[2] = 1.0f;
    bl.imu(1, {s});
    br.imu(1, {s});
  }
  bl.write(dir.file("l.aedat4"));
  br.write(dir.file("r.aedat4"));
  SourceOptions o;
  o.right_file = dir.file("r.aedat4");
  const Drained d = drain(dir.file("l.aedat4"), o);
  EXPECT_TRUE(d.info.has_right);
  EXPECT_TRUE(d.info.has_imu);
  EXPECT_EQ(d.left, l);
  EXPECT_EQ(d.right, r);
  EXPECT_EQ(d.imu.size(), 10u);  // the left file's only
  EXPECT_TRUE(d.in_interval);
}

TEST(FileStereo, SecondEventStreamOfOneAedat4FileAsTheRightCamera) {
  test::TempDir dir;
  const std::vector<test::DvStream> streams = {{0, "EVTS", "events_left", 346, 260},
                                               {1, "EVTS", "events_right", 346, 260}};
  const std::int64_t t0 = 1'600'000'000'000'000;
  const EventArray l = test::make_events(49, 8000, 346, 260, t0, 3e5);
  const EventArray r = test::make_events(50, 8000, 346, 260, t0, 3e5);
  test::Aedat4Builder b(streams, test::Compress::kNone);
  for (std::size_t at = 0; at < l.size(); at += 1000) {
    b.events(0, slice(l, at, 1000));
    b.events(1, slice(r, at, 1000));
  }
  b.write(dir.file("s.aedat4"));
  SourceOptions o;
  const Drained mono = drain(dir.file("s.aedat4"), o);
  EXPECT_FALSE(mono.info.has_right);
  EXPECT_NE(mono.info.summary.find("2 event streams"), std::string::npos) << mono.info.summary;
  o.right_topic = "events_right";
  const Drained d = drain(dir.file("s.aedat4"), o);
  EXPECT_TRUE(d.info.has_right);
  EXPECT_EQ(d.left, l);
  EXPECT_EQ(d.right, r);
}

TEST(FileStereo, RightFileOrImuCsvOnOtherFormatsIsAnError) {
  test::TempDir dir;
  { std::ofstream(dir.file("events.txt")) << "0.001 1 2 1\n0.002 3 4 0\n"; }
  test::write_raw(dir.file("r.raw"), {"format EVT3;height=480;width=640"}, {});
  SourceOptions o;
  o.right_file = dir.file("r.raw");
  EXPECT_THROW(open_event_source(dir.path().string(), o), InputError);  // an ECD folder
  o = SourceOptions{};
  o.right_file = dir.file("events.txt");  // not a camera file
  EXPECT_THROW(open_event_source(dir.file("r.raw"), o), InputError);
}

}  // namespace
}  // namespace aquaev::io
