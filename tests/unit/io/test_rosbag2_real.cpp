/// The real ROS2 recordings in ../shared/data (README.md there): event_camera_py's MCAP bag
/// (libcaer_cmp) must give the upstream test's 360,223 OFF / 211,043 ON events, and
/// event_camera_codecs' SQLite bags (evt3 with triggers, libcaer across a time-stamp rollover) the
/// upstream decoder test's sums of t, x, y and p over all CD events, exactly.

#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "aquaev/io/cdr.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"
#include "aquaev/io/rosbag2_reader.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

const std::string kMcap = test::shared_data("event_camera_py/test_events_2");
const std::string kEvt3 = test::shared_data("event_camera_codecs/test_data_evt3_trigger");
const std::string kCaer = test::shared_data("event_camera_codecs/test_data_libcaer_rollover");

#define SKIP_WITHOUT(path) \
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real data absent: " << (path)
#define SKIP_WITHOUT_SQLITE() \
  if (!rosbag2_sqlite_available()) GTEST_SKIP() << "built without libsqlite3"

/// Upstream's checksums: sums over all CD events, unsigned 64-bit (wrapping).
struct Sums {
  std::uint64_t t = 0, x = 0, y = 0, p = 0, n = 0;
  std::uint64_t messages = 0;
  bool monotonic = true;
};

/// Decodes every EventPacket of a bag with one PacketDecoder (as upstream's decoder factory keeps
/// one decoder per topic) and sums the events; with sensor_time, evt3 times are the sensor's
/// (upstream's evt3 decoder reports sensor time, not ROS time).
Sums sum_events(const std::string& bag, bool sensor_time) {
  Rosbag2Reader r(bag);
  rosmsg::PacketDecoder dec;
  Sums s;
  EventArray ev;
  TimeNs last = std::numeric_limits<TimeNs>::min();
  Rosbag2Message m;
  while (r.next(m)) {
    ++s.messages;
    const auto p = cdr::parse_event_packet(m.data);
    ev.clear();
    dec.decode(p, ev);
    const auto offset = static_cast<std::uint64_t>(sensor_time ? dec.evt3_time_offset_ns() : 0);
    for (const Event& e : ev) {
      s.t += static_cast<std::uint64_t>(e.t_ns) - offset;
      s.x += e.x;
      s.y += e.y;
      s.p += e.polarity ? 1 : 0;
      ++s.n;
      if (e.t_ns < last) s.monotonic = false;
      last = e.t_ns;
    }
  }
  EXPECT_TRUE(r.recovery().clean()) << (r.recovery().notes.empty() ? "" : r.recovery().notes[0]);
  return s;
}

TEST(Rosbag2Real, McapLibcaerCmpInspectGivesUpstreamCounts) {
  SKIP_WITHOUT(kMcap);
  // The folder, its metadata.yaml and the .mcap file itself all work.
  for (const std::string& path :
       {kMcap, kMcap + "/metadata.yaml", kMcap + "/test_events_2_0.mcap"}) {
    const InputSummary s = inspect_input(path);
    EXPECT_EQ(s.format, "rosbag2") << path;
    EXPECT_EQ(s.storage, "mcap");
    ASSERT_EQ(s.topics.size(), 1u);
    const TopicSummary& t = s.topics[0];
    EXPECT_EQ(t.name, "/event_camera/events");
    EXPECT_EQ(t.type, "event_camera_msgs/msg/EventPacket");
    EXPECT_EQ(t.encoding, "libcaer_cmp");
    EXPECT_EQ(t.messages, 100u);
    EXPECT_EQ(t.width, 346);
    EXPECT_EQ(t.height, 260);
    EXPECT_EQ(t.off, 360223u);
    EXPECT_EQ(t.on, 211043u);
    EXPECT_EQ(t.events, 571266u);
    EXPECT_EQ(t.out_of_bounds, 0u);
    EXPECT_TRUE(s.recovery.clean());
    EXPECT_NEAR(static_cast<double>(s.t_end_ns - s.t_begin_ns) * 1e-9, 0.99, 0.01);
  }
}

TEST(Rosbag2Real, SqliteEvt3SumsMatchUpstream) {
  SKIP_WITHOUT(kEvt3);
  SKIP_WITHOUT_SQLITE();
  const Sums s = sum_events(kEvt3, /*sensor_time=*/true);
  EXPECT_EQ(s.messages, 105u);
  EXPECT_EQ(s.t, 1222326831810000ull);
  EXPECT_EQ(s.x, 42078718ull);
  EXPECT_EQ(s.y, 31656267ull);
  EXPECT_EQ(s.p, 41439ull);
}

TEST(Rosbag2Real, SqliteLibcaerRolloverSumsMatchUpstreamAndTimesNeverJumpBack) {
  SKIP_WITHOUT(kCaer);
  SKIP_WITHOUT_SQLITE();
  const Sums s = sum_events(kCaer, /*sensor_time=*/false);
  EXPECT_EQ(s.messages, 201u);
  EXPECT_EQ(s.t, 15762826572202229126ull);
  EXPECT_EQ(s.x, 111651612ull);
  EXPECT_EQ(s.y, 82801007ull);
  EXPECT_EQ(s.p, 181908ull);
  EXPECT_TRUE(s.monotonic);

  // Upstream's summary of the first message.
  Rosbag2Reader r(kCaer);
  Rosbag2Message m;
  ASSERT_TRUE(r.next(m));
  rosmsg::PacketDecoder dec;
  EventArray ev;
  dec.decode(cdr::parse_event_packet(m.data), ev);
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.front().t_ns, 1702309120762236018);
  EXPECT_EQ(ev.back().t_ns, 1702309120772213018);
  EXPECT_EQ(dec.counts().off, 741u);
  EXPECT_EQ(dec.counts().on, 872u);
}

/// Every file through open_event_source: every event delivered once, in packet order, and the
/// same counts as inspect.
TEST(Rosbag2Real, SourceDeliversEveryEvent) {
  for (const std::string& bag : {kMcap, kEvt3, kCaer}) {
    if (!std::filesystem::exists(bag)) GTEST_SKIP() << "real data absent: " << bag;
    if (bag != kMcap && !rosbag2_sqlite_available()) continue;
    const InputSummary sum = inspect_input(bag);
    ASSERT_EQ(sum.topics.size(), 1u);
    SourceOptions opt;
    opt.left_topic = "/event_camera/events";
    auto src = open_event_source(bag, opt);
    const SourceInfo info = src->info();
    EXPECT_EQ(info.format, "rosbag2");
    EXPECT_FALSE(info.has_right);
    EXPECT_FALSE(info.has_imu);
    EXPECT_NE(info.summary.find("monocular"), std::string::npos) << info.summary;
    EXPECT_EQ(info.width, sum.topics[0].width);
    EXPECT_EQ(info.height, sum.topics[0].height);
    EXPECT_TRUE(info.warnings.empty());
    std::uint64_t on = 0, off = 0;
    TimeNs prev_ref = std::numeric_limits<TimeNs>::min();
    while (auto p = src->next()) {
      EXPECT_GT(p->t_ref_ns, prev_ref);
      for (const Event& e : p->left) {
        EXPECT_GT(e.t_ns, prev_ref);
        EXPECT_LE(e.t_ns, p->t_ref_ns);
        ++(e.polarity ? on : off);
      }
      prev_ref = p->t_ref_ns;
    }
    const SourceStats st = src->stats();
    EXPECT_EQ(st.dropped_late_events, 0u) << bag;
    EXPECT_EQ(st.messages, sum.topics[0].messages);
    EXPECT_EQ(on, sum.topics[0].on) << bag;
    EXPECT_EQ(off, sum.topics[0].off) << bag;
    EXPECT_EQ(st.damaged_chunks, 0u);
  }
}

}  // namespace
}  // namespace aquaev::io
