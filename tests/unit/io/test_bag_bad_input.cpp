/// Bad bags: truncated at arbitrary bytes, corrupted, unknown types, events outside the sensor,
/// out-of-order arrays, empty arrays, IMU gaps. Each is an InputError or a counted warning.

#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

constexpr TimeNs kT0 = 1'700'000'000'000'000'000;
constexpr TimeNs kMs = 1'000'000;

#define SKIP_WITHOUT_ROSBAG() \
  if (!bag_support_available()) GTEST_SKIP() << "built without rosbag support"

EventArray ramp(TimeNs from, int n, TimeNs step, std::uint16_t x = 1) {
  EventArray e;
  for (int i = 0; i < n; ++i) e.push_back(Event{from + i * step, x, 2, (i % 3) == 0});
  return e;
}

/// 40 ms of stereo events in 10 messages per camera + 1 kHz IMU.
std::uint64_t write_small(const std::string& path) {
  BagWriter w(path);
  std::uint64_t n = 0;
  for (int m = 0; m < 10; ++m) {
    const EventArray e = ramp(kT0 + m * 4 * kMs + 1, 200, 20'000);
    w.write_events("/davis_left/events", kT0 + (m + 1) * 4 * kMs, e, 100, 100);
    w.write_events("/davis_right/events", kT0 + (m + 1) * 4 * kMs, e, 100, 100);
    n += 2 * e.size();
    for (int i = 0; i < 4; ++i)
      w.write_imu("/davis_left/imu", ImuSample{kT0 + (4 * m + i) * kMs, {}, {}});
  }
  return n;
}

using test::slurp;
using test::spill;

/// Drains a source; returns the events delivered (or -1 on InputError).
std::int64_t drain(const std::string& path, SourceStats* st = nullptr, SourceOptions opt = {}) {
  try {
    auto src = open_event_source(path, opt);
    std::int64_t n = 0;
    while (auto p = src->next()) n += static_cast<std::int64_t>(p->left.size() + p->right.size());
    if (st != nullptr) *st = src->stats();
    return n;
  } catch (const InputError&) {
    return -1;
  }
}

TEST(BagBadInput, TruncatedAnywhereIsAnErrorOrAShorterStream) {
  SKIP_WITHOUT_ROSBAG();
  test::TempDir dir;
  const std::uint64_t total = write_small(dir.file("full.bag"));
  ASSERT_EQ(drain(dir.file("full.bag")), static_cast<std::int64_t>(total));
  const auto bytes = slurp(dir.file("full.bag"));
  std::mt19937 rng(3);
  std::vector<std::size_t> cuts = {
      0, 1, 5, 12, 13, 14, 100, 4096, 4200, bytes.size() - 1, bytes.size() - 100};
  for (int i = 0; i < 40; ++i) cuts.push_back(rng() % bytes.size());
  int errors = 0;
  for (std::size_t cut : cuts) {
    spill(dir.file("cut.bag"), bytes, cut);
    const std::int64_t n = drain(dir.file("cut.bag"));
    EXPECT_LE(n, static_cast<std::int64_t>(total)) << "cut at " << cut;
    if (n < 0) ++errors;
    // inspect must not crash either
    try {
      (void)inspect_input(dir.file("cut.bag"));
    } catch (const InputError&) {
    }
  }
  EXPECT_GT(errors, 0);
}

TEST(BagBadInput, CorruptedMessageBytesAreAnErrorOrCounted) {
  SKIP_WITHOUT_ROSBAG();
  test::TempDir dir;
  write_small(dir.file("full.bag"));
  const auto bytes = slurp(dir.file("full.bag"));
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    auto b = bytes;
    // corrupt a few bytes inside the first half (chunks), not the header and index
    for (int k = 0; k < 4; ++k)
      b[4096 + rng() % (b.size() / 2)] ^= static_cast<char>(1 + rng() % 255);
    spill(dir.file("bad.bag"), b, b.size());
    SourceStats st;
    (void)drain(dir.file("bad.bag"), &st);  // must return (error or data), never crash or hang
  }
  SUCCEED();
}

TEST(BagBadInput, UnknownTypeOnTheEventTopicIsAnError) {
  SKIP_WITHOUT_ROSBAG();
  test::TempDir dir;
  write_small(dir.file("full.bag"));
  auto b = slurp(dir.file("full.bag"));
  // rename the type in every connection record: "dvs_msgs/EventArray" -> "xyz_msgs/EventArray"
  const std::string from = "type=dvs_msgs/EventArray", to = "type=xyz_msgs/EventArray";
  std::string s(b.begin(), b.end());
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at))
    s.replace(at, from.size(), to);
  spill(dir.file("renamed.bag"), std::vector<char>(s.begin(), s.end()), s.size());
  try {
    open_event_source(dir.file("renamed.bag"), SourceOptions{});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("xyz_msgs/EventArray"), std::string::npos) << e.what();
  }
  const InputSummary sum = inspect_input(dir.file("renamed.bag"));
  for (const auto& t : sum.topics) {
    if (t.type == "xyz_msgs/EventArray") {
      EXPECT_FALSE(t.decoded);
    }
  }
  // an IMU topic given as the event topic is an error too
  SourceOptions o;
  o.left_topic = "/davis_left/imu";
  EXPECT_THROW(open_event_source(dir.file("full.bag"), o), InputError);
}

TEST(BagBadInput, OutOfBoundsEmptyAndOutOfOrderAreCounted) {
  SKIP_WITHOUT_ROSBAG();
  test::TempDir dir;
  {
    BagWriter w(dir.file("odd.bag"));
    EventArray a = ramp(kT0 + 1, 100, 10'000);
    a[10].x = 100;  // outside 100x50
    a[20].y = 50;
    w.write_events("/davis_left/events", kT0 + kMs, a, 100, 50);
    w.write_events("/davis_left/events", kT0 + 2 * kMs, {}, 100, 50);  // empty
    // 2 events older than the previous message's newest (within the 5 ms window)
    w.write_events("/davis_left/events", kT0 + 3 * kMs,
                   {Event{kT0 + 500'000, 3, 3, true}, Event{kT0 + 400'000, 4, 4, false}}, 100, 50);
    w.write_events("/davis_left/events", kT0 + 100 * kMs, ramp(kT0 + 90 * kMs, 10, kMs), 100, 50);
  }
  SourceStats st;
  SourceOptions o;
  o.right_topic = "";
  o.imu_topic = "";
  const std::int64_t n = drain(dir.file("odd.bag"), &st, o);
  EXPECT_EQ(st.dropped_out_of_bounds, 2u);
  EXPECT_EQ(st.empty_messages, 1u);
  EXPECT_EQ(st.resorted_events, 2u);
  EXPECT_EQ(n, 98 + 2 + 10);
  // with dropping off, they are kept
  o.drop_out_of_bounds = false;
  EXPECT_EQ(drain(dir.file("odd.bag"), &st, o), 100 + 2 + 10);
}

TEST(BagBadInput, ImuGapsAreCounted) {
  SKIP_WITHOUT_ROSBAG();
  test::TempDir dir;
  {
    BagWriter w(dir.file("gap.bag"));
    w.write_events("/davis_left/events", kT0 + 200 * kMs, ramp(kT0 + 1, 200, kMs), 10, 10);
    for (int i = 0; i < 200; ++i) {
      if (i >= 100 && i < 120) continue;  // 20 ms hole in a 1 kHz stream
      w.write_imu("/davis_left/imu", ImuSample{kT0 + i * kMs, {}, {}});
    }
  }
  SourceStats st;
  EXPECT_EQ(drain(dir.file("gap.bag"), &st), 200);
  EXPECT_EQ(st.imu_gaps, 1u);
}

}  // namespace
}  // namespace aquaev::io
