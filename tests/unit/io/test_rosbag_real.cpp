/// The real Prophesee recording from event_camera_py (EVT 3.0 in event_camera_msgs/EventPacket):
/// the upstream project's own test expects 218,291 OFF and 125,183 ON CD events.

#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

const std::string kBag = test::shared_data("event_camera_py/test_events_1.bag");

#define SKIP_WITHOUT_BAG() \
  if (!std::filesystem::exists(kBag)) GTEST_SKIP() << "real data absent: " << kBag

TEST(RosbagReal, InspectFindsUpstreamCounts) {
  SKIP_WITHOUT_BAG();
  const InputSummary s = inspect_input(kBag);
  EXPECT_EQ(s.format, "rosbag");
  ASSERT_EQ(s.topics.size(), 1u);
  const TopicSummary& t = s.topics[0];
  EXPECT_EQ(t.name, "/event_camera/events");
  EXPECT_EQ(t.type, "event_camera_msgs/EventPacket");
  EXPECT_EQ(t.encoding, "evt3");
  EXPECT_EQ(t.messages, 517u);
  EXPECT_EQ(t.width, 640);
  EXPECT_EQ(t.height, 480);
  EXPECT_EQ(t.off, 218291u);
  EXPECT_EQ(t.on, 125183u);
  EXPECT_EQ(t.events, 343474u);
  EXPECT_GT(t.triggers, 0u);  // the README says the recording carries trigger words
  EXPECT_NEAR(static_cast<double>(s.t_end_ns - s.t_begin_ns) * 1e-9, 2.08, 0.01);
}

TEST(RosbagReal, SourceDeliversEveryEventInOrder) {
  SKIP_WITHOUT_BAG();
  SourceOptions opt;
  opt.left_topic = "/event_camera/events";
  auto src = open_event_source(kBag, opt);
  const SourceInfo info = src->info();
  EXPECT_EQ(info.format, "rosbag");
  EXPECT_FALSE(info.has_right);
  EXPECT_NE(info.summary.find("monocular"), std::string::npos) << info.summary;
  EXPECT_EQ(info.width, 640);
  EXPECT_EQ(info.height, 480);
  std::uint64_t on = 0, off = 0, packets = 0;
  TimeNs prev_ref = std::numeric_limits<TimeNs>::min();
  TimeNs prev_t = std::numeric_limits<TimeNs>::min();
  while (auto p = src->next()) {
    ++packets;
    EXPECT_GT(p->t_ref_ns, prev_ref);
    for (const Event& e : p->left) {
      EXPECT_GT(e.t_ns, prev_ref);
      EXPECT_LE(e.t_ns, p->t_ref_ns);
      EXPECT_GE(e.t_ns, prev_t);
      prev_t = e.t_ns;
      ++(e.polarity ? on : off);
    }
    EXPECT_TRUE(p->right.empty());
    prev_ref = p->t_ref_ns;
  }
  const SourceStats st = src->stats();
  EXPECT_EQ(st.dropped_late_events, 0u);
  EXPECT_EQ(st.messages, 517u);
  // Sensor-time jitter inside EVT3 words is re-sorted, never dropped: the totals are exact.
  EXPECT_EQ(off, 218291u);
  EXPECT_EQ(on, 125183u);
  EXPECT_EQ(st.events_left, 343474u);
  // 2.08 s at 60 Hz
  EXPECT_NEAR(static_cast<double>(packets), 2.08 * 60, 3);
}

TEST(RosbagReal, MissingTopicListsTheTopics) {
  SKIP_WITHOUT_BAG();
  SourceOptions opt;  // default left topic /davis_left/events is not in this bag
  try {
    open_event_source(kBag, opt);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("/davis_left/events"), std::string::npos) << m;
    EXPECT_NE(m.find("/event_camera/events (event_camera_msgs/EventPacket)"), std::string::npos)
        << m;
  }
}

}  // namespace
}  // namespace aquaev::io
