/// Packet cutting: boundaries, the sort window, late events, follow mode, IMU, lookahead, gaps.

#include <gtest/gtest.h>

#include "aquaev/io/packetizer.hpp"

namespace aquaev::io {
namespace {

constexpr TimeNs kMs = 1'000'000;

EventArray ramp(TimeNs from, TimeNs to, TimeNs step, std::uint16_t x = 0) {
  EventArray e;
  for (TimeNs t = from; t <= to; t += step) e.push_back(Event{t, x, 0, true});
  return e;
}

std::vector<StereoEventPacket> drain(Packetizer& p) {
  std::vector<StereoEventPacket> out;
  while (auto k = p.next()) out.push_back(std::move(*k));
  return out;
}

TEST(Packetizer, FixedRateBoundariesAndIntervals) {
  SourceOptions o;
  o.packet_rate_hz = 100.0;
  Packetizer p(o, false, false);
  const TimeNs t0 = 5 * kMs;
  for (int m = 0; m < 10; ++m) {
    p.add_events(0, ramp(t0 + m * 7 * kMs, t0 + (m + 1) * 7 * kMs - 1, 100'000));
    p.end_left_message();
  }
  auto packets = drain(p);
  p.finish();
  for (auto& k : drain(p)) packets.push_back(std::move(k));
  ASSERT_GE(packets.size(), 7u);
  std::size_t n = 0;
  TimeNs prev = 0;
  for (std::size_t k = 0; k < packets.size(); ++k) {
    EXPECT_EQ(packets[k].t_ref_ns, t0 - 1 + static_cast<TimeNs>(k + 1) * 10 * kMs);
    for (const Event& e : packets[k].left) {
      EXPECT_LE(e.t_ns, packets[k].t_ref_ns);
      if (k > 0) {
        EXPECT_GT(e.t_ns, packets[k - 1].t_ref_ns);
      }
      EXPECT_GE(e.t_ns, prev);
      prev = e.t_ns;
    }
    n += packets[k].left.size();
  }
  EXPECT_EQ(n, 700u);  // 10 messages x 70 events: every event reaches a packet
  EXPECT_EQ(p.stats().events_left, 700u);
  EXPECT_TRUE(p.done());
  EXPECT_EQ(p.next(), std::nullopt);
}

TEST(Packetizer, SortsWithinTheWindowAndCountsLateEvents) {
  SourceOptions o;
  o.packet_rate_hz = 1000.0;  // 1 ms packets
  o.sort_window_ms = 2.0;
  Packetizer p(o, false, false);
  p.add_events(0, ramp(1 * kMs, 4 * kMs, kMs / 10));
  // older than the newest event but not yet cut: re-sorted into place
  p.add_events(0, {{Event{3 * kMs + 5, 9, 9, false}, Event{2 * kMs + 5, 8, 8, false}}});
  std::vector<StereoEventPacket> out = drain(p);
  // the first packets are cut (data reaches 4 ms, window 2 ms): an event at 1.5 ms is late now
  ASSERT_FALSE(out.empty());
  p.add_events(0, {{Event{out.back().t_ref_ns - 10, 7, 7, true}}});
  p.add_events(0, ramp(5 * kMs, 9 * kMs, kMs));
  p.finish();
  for (auto& k : drain(p)) out.push_back(std::move(k));
  EventArray all;
  for (const auto& k : out) all.insert(all.end(), k.left.begin(), k.left.end());
  EXPECT_TRUE(std::is_sorted(all.begin(), all.end(),
                             [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; }));
  EXPECT_EQ(p.stats().resorted_events, 2u);
  EXPECT_EQ(p.stats().dropped_late_events, 1u);
  EXPECT_EQ(all.size(), 31u + 2u + 5u);
}

TEST(Packetizer, FollowsLeftMessages) {
  SourceOptions o;
  o.follow_left_messages = true;
  o.sort_window_ms = 0.0;
  Packetizer p(o, true, false);
  p.add_events(0, ramp(10, 50, 10));
  p.end_left_message();
  p.add_events(1, ramp(15, 75, 10, 1));
  p.add_events(0, ramp(60, 90, 10));
  p.end_left_message();
  p.finish();
  const auto out = drain(p);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].t_ref_ns, 50);
  EXPECT_EQ(out[0].left.size(), 5u);
  EXPECT_EQ(out[0].right.size(), 4u);  // 15..45
  EXPECT_EQ(out[1].t_ref_ns, 90);
  EXPECT_EQ(out[1].left.size(), 4u);
  EXPECT_EQ(out[1].right.size(), 3u);  // 55..75
}

TEST(Packetizer, ImuUpToTrefSortedGapsCounted) {
  SourceOptions o;
  o.packet_rate_hz = 100.0;
  Packetizer p(o, false, true);
  p.add_events(0, ramp(kMs, 100 * kMs, kMs));
  for (int i = 0; i <= 100; ++i) {
    if (i == 50 || i == 51 || (i > 60 && i < 70)) continue;  // 9 missing in a row -> one gap
    p.add_imu(ImuSample{i * kMs, {}, {}});
  }
  p.add_imu(ImuSample{50 * kMs, {}, {}});  // late, out of order: re-sorted
  p.finish();
  const auto out = drain(p);
  std::vector<TimeNs> t;
  for (const auto& k : out) {
    for (const auto& s : k.imu) {
      EXPECT_LE(s.t_ns, k.t_ref_ns);
      t.push_back(s.t_ns);
    }
  }
  EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
  EXPECT_EQ(p.stats().imu_out_of_order, 1u);
  EXPECT_EQ(p.stats().imu_gaps, 1u);
  EXPECT_EQ(t.size(), 101u - 10u);
}

TEST(Packetizer, StalledRightStreamCannotGrowMemory) {
  SourceOptions o;
  o.packet_rate_hz = 1000.0;
  o.max_lookahead_ms = 50.0;
  Packetizer p(o, true, false);  // stereo, but the right camera never sends
  std::size_t packets = 0, peak = 0;
  for (int m = 0; m < 2000; ++m) {
    p.add_events(0, ramp(m * kMs + 1, (m + 1) * kMs, kMs / 100));
    while (p.next()) ++packets;
    peak = std::max(peak, p.buffered_events());
  }
  EXPECT_GT(packets, 1900u);
  EXPECT_LE(peak, 52u * 100u);  // lookahead (50 ms) of data, not the input's length
}

TEST(Packetizer, LongGapIsSkippedNotFilled) {
  SourceOptions o;
  Packetizer p(o, false, false);
  p.add_events(0, ramp(kMs, 2 * kMs, kMs));
  p.add_events(0, ramp(1000 * TimeNs{1000000000}, 1000 * TimeNs{1000000000} + kMs, kMs));
  p.finish();
  const auto out = drain(p);
  EXPECT_LT(out.size(), 10u);
  EXPECT_EQ(p.stats().skipped_gaps, 1u);
  std::size_t n = 0;
  for (const auto& k : out) n += k.left.size();
  EXPECT_EQ(n, 4u);
}

TEST(Packetizer, TheGridDoesNotDependOnWhichCameraCameFirst) {
  // Live, the first left and right messages arrive in either order: the same packets.
  SourceOptions o;
  o.packet_rate_hz = 100.0;
  auto run = [&](bool right_first) {
    Packetizer p(o, true, false);
    for (int m = 0; m < 8; ++m) {
      const auto l = ramp(3 * kMs + m * 7 * kMs, 3 * kMs + (m + 1) * 7 * kMs - 1, 100'000, 1);
      const auto r = ramp(4 * kMs + m * 7 * kMs, 4 * kMs + (m + 1) * 7 * kMs - 1, 100'000, 2);
      if (right_first) p.add_events(1, r);
      p.add_events(0, l);
      p.end_left_message();
      if (!right_first) p.add_events(1, r);
    }
    auto packets = drain(p);
    p.finish();
    for (auto& k : drain(p)) packets.push_back(std::move(k));
    return packets;
  };
  const auto a = run(false), b = run(true);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.front().t_ref_ns, 3 * kMs - 1 + 10 * kMs);  // anchored to the left's first event
  EXPECT_EQ(a, b);
}

TEST(Packetizer, RightEventsWithoutAnyLeftOneStillComeOut) {
  SourceOptions o;
  o.packet_rate_hz = 100.0;
  Packetizer p(o, true, false);
  p.add_events(1, ramp(kMs, 30 * kMs, kMs));
  EXPECT_FALSE(p.ready());
  p.finish();
  std::size_t n = 0;
  for (const auto& k : drain(p)) n += k.right.size();
  EXPECT_EQ(n, 30u);
  EXPECT_TRUE(p.done());
}

}  // namespace
}  // namespace aquaev::io
