/// Hand-written ROS1 (de)serialisation and the EventPacket codecs (no ROS needed).

#include <cstring>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/ros_messages.hpp"

namespace aquaev::io::rosmsg {
namespace {

constexpr TimeNs kT0 = 1'675'956'550'318'916'461;

std::vector<std::uint8_t> words16(std::initializer_list<std::uint16_t> w) {
  std::vector<std::uint8_t> b(w.size() * 2);
  std::size_t i = 0;
  for (std::uint16_t v : w) {
    std::memcpy(b.data() + 2 * i++, &v, 2);
  }
  return b;
}

EventPacket packet(const std::vector<std::uint8_t>& payload, const std::string& enc,
                   TimeNs stamp = kT0, std::uint64_t time_base = 0) {
  EventPacket p;
  p.header.stamp_ns = stamp;
  p.width = 640;
  p.height = 480;
  p.time_base = time_base;
  p.encoding = enc;
  p.events = payload;
  return p;
}

TEST(RosMessages, EventArrayRoundTrip) {
  EventArray ev = {{kT0, 1, 2, true}, {kT0 + 5, 345, 259, false}, {kT0 + 999'999'999, 0, 0, true}};
  std::vector<std::uint8_t> bytes;
  serialize_event_array(bytes, 42, kT0, "cam0", ev, 346, 260);
  EXPECT_EQ(bytes.size(), 4 + 8 + 4 + 4 + 4 + 4 + 4 + 3 * 13u);
  EventArray back = {{7, 7, 7, false}};  // decode appends
  const auto info = decode_event_array(bytes, back);
  EXPECT_EQ(info.header.seq, 42u);
  EXPECT_EQ(info.header.stamp_ns, kT0);
  EXPECT_EQ(info.header.frame_id, "cam0");
  EXPECT_EQ(info.width, 346u);
  EXPECT_EQ(info.height, 260u);
  ASSERT_EQ(back.size(), 4u);
  EXPECT_EQ(EventArray(back.begin() + 1, back.end()), ev);
}

TEST(RosMessages, ImuAndPoseRoundTrip) {
  ImuSample s;
  s.t_ns = kT0;
  s.acc = {0.1, -9.8, 3.25};
  s.gyro = {1e-3, -2e-3, 0.5};
  std::vector<std::uint8_t> b;
  serialize_imu(b, 1, "imu", s);
  EXPECT_EQ(b.size(), 4 + 8 + 4 + 3 + (4 + 9 + 3 + 9 + 3 + 9) * 8u);
  EXPECT_EQ(decode_imu(b), s);
  PoseStamped p;
  p.t_ns = kT0 + 3;
  p.p_w_b = {1, 2, 3};
  p.q_w_b = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
  serialize_pose_stamped(b, 2, "world", p);
  EXPECT_EQ(decode_pose_stamped(b), p);
}

TEST(RosMessages, EveryTruncationThrows) {
  EventArray ev = {{kT0, 1, 2, true}, {kT0 + 5, 3, 4, false}};
  std::vector<std::uint8_t> arr, imu, pose, pkt;
  serialize_event_array(arr, 0, kT0, "f", ev, 10, 10);
  serialize_imu(imu, 0, "f", ImuSample{});
  serialize_pose_stamped(pose, 0, "f", PoseStamped{kT0, {}, {}});
  const auto payload = words16({0x8001, 0x6002, 0x0003, 0x2004});
  serialize_event_packet(pkt, packet(payload, "evt3"));
  for (std::size_t n = 0; n < arr.size(); ++n) {
    EventArray out;
    EXPECT_THROW(decode_event_array({arr.data(), n}, out), InputError) << n;
  }
  for (std::size_t n = 0; n < imu.size(); ++n)
    EXPECT_THROW(decode_imu({imu.data(), n}), InputError);
  for (std::size_t n = 0; n < pose.size(); ++n) {
    EXPECT_THROW(decode_pose_stamped({pose.data(), n}), InputError);
  }
  for (std::size_t n = 0; n < pkt.size(); ++n) {
    EXPECT_THROW(parse_event_packet({pkt.data(), n}), InputError);
  }
  const EventPacket back = parse_event_packet(pkt);
  EXPECT_EQ(back.encoding, "evt3");
  EXPECT_EQ(std::vector<std::uint8_t>(back.events.begin(), back.events.end()), payload);
}

TEST(RosMessages, HugeCountIsAnErrorNotAnAllocation) {
  std::vector<std::uint8_t> arr;
  serialize_event_array(arr, 0, kT0, "", {}, 10, 10);
  const std::uint32_t n = 0xFFFFFFFFu;
  std::memcpy(arr.data() + arr.size() - 4, &n, 4);
  EventArray out;
  EXPECT_THROW(decode_event_array(arr, out), InputError);
  EXPECT_TRUE(out.empty());
}

TEST(RosMessages, KindChecksTheMd5) {
  EXPECT_EQ(kind_of("dvs_msgs/EventArray", "5e8beee5a6c107e504c2e78903c224b8"), Kind::kEventArray);
  EXPECT_EQ(kind_of("prophesee_event_msgs/EventArray", "5e8beee5a6c107e504c2e78903c224b8"),
            Kind::kEventArray);
  EXPECT_EQ(kind_of("dvs_msgs/EventArray", "00000000000000000000000000000000"), Kind::kUnknown);
  EXPECT_EQ(kind_of("sensor_msgs/Image", ""), Kind::kUnknown);
  EXPECT_EQ(kind_of("nav_msgs/Odometry", "*"), Kind::kOdometry);
}

TEST(Evt3, DecodesAddressesVectorsAndTime) {
  // time = (0x123 << 12 | 0x456) us; y = 7; single x=10 ON; vector base x=20 OFF, mask 0b101 (12)
  // -> x 20, 22; then vect8 mask 0b1 -> x 32; trigger; then x=700 (outside 640) dropped.
  const auto w = words16({0x2005,  // ADDR_X before any time: not emitted
                          0x8123, 0x6456, 0x0007, 0x2000 | 0x0800 | 10, 0x3000 | 20, 0x4005, 0x5001,
                          0xA001, 0x2000 | 700, 0x6457, 0x2000 | 11});
  PacketDecoder d;
  EventArray out;
  d.decode(packet(w, "evt3"), out);
  const TimeNs sensor0 = ((0x123ll << 12) | 0x456) * 1000;
  ASSERT_EQ(out.size(), 5u);
  EXPECT_EQ(out[0], (Event{kT0, 10, 7, true}));  // the first valid time maps to the stamp
  EXPECT_EQ(out[1], (Event{kT0, 20, 7, false}));
  EXPECT_EQ(out[2], (Event{kT0, 22, 7, false}));
  EXPECT_EQ(out[3], (Event{kT0, 32, 7, false}));
  EXPECT_EQ(out[4], (Event{kT0 + 1000, 11, 7, false}));
  EXPECT_EQ(d.counts().on, 1u);
  EXPECT_EQ(d.counts().off, 4u);
  EXPECT_EQ(d.counts().out_of_bounds, 1u);
  EXPECT_EQ(d.counts().triggers, 1u);
  EXPECT_EQ(d.counts().before_time, 1u);
  (void)sensor0;
}

TEST(Evt3, StateCarriesAcrossPacketsAndRollsOver) {
  PacketDecoder d;
  EventArray out;
  d.decode(packet(words16({0x8FFF, 0x6FFF, 0x0001}), "evt3"), out);  // time 2^24-1 us
  // next packet: time high wraps to 0 -> +2^24 us; the y from the last packet still holds
  d.decode(packet(words16({0x8000, 0x6001, 0x2003}), "evt3", kT0 + 999), out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_ns, kT0 + 2 * 1000);  // (2^24 + 1) - (2^24 - 1) = 2 us later
  EXPECT_EQ(out[0].y, 1);
  // a small step back of time high is jitter, not a rollover
  d.decode(packet(words16({0x8002, 0x8001, 0x6000, 0x2004}), "evt3"), out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].t_ns, out[0].t_ns + ((1 << 12) - 1) * 1000);
}

TEST(Mono, DecodesWords) {
  auto word = [](std::uint32_t dt, std::uint16_t x, std::uint16_t y, bool p) {
    return std::uint64_t{dt} | (std::uint64_t{x} << 32) | (std::uint64_t{y} << 48) |
           (std::uint64_t{p} << 63);
  };
  const std::uint64_t w[3] = {word(5, 10, 20, true), word(7, 639, 479, false),
                              word(9, 640, 0, true)};
  std::vector<std::uint8_t> b(sizeof w);
  std::memcpy(b.data(), w, sizeof w);
  PacketDecoder d;
  EventArray out;
  d.decode(packet(b, "mono", kT0, 1'000'000'000), out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], (Event{1'000'000'005, 10, 20, true}));
  EXPECT_EQ(out[1], (Event{1'000'000'007, 639, 479, false}));
  EXPECT_EQ(d.counts().out_of_bounds, 1u);
}

TEST(Libcaer, DecodesPolarityEventsWithRollover) {
  auto ev = [](std::uint16_t x, std::uint16_t y, bool p, std::int32_t ts) {
    std::array<std::uint8_t, 8> b{};
    const std::uint32_t data =
        (std::uint32_t{x} << 17) | (std::uint32_t{y} << 2) | (p ? 2u : 0u) | 1u;
    std::memcpy(b.data(), &data, 4);
    std::memcpy(b.data() + 4, &ts, 4);
    return b;
  };
  std::vector<std::uint8_t> b;
  for (const auto& e : {ev(3, 4, true, 0x7FFFFFF0), ev(5, 6, false, 0x10)})
    b.insert(b.end(), e.begin(), e.end());
  PacketDecoder d;
  EventArray out;
  d.decode(packet(b, "libcaer", kT0, 1000), out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], (Event{1000 + TimeNs{0x7FFFFFF0} * 1000, 3, 4, true}));
  EXPECT_EQ(out[1], (Event{1000 + ((TimeNs{1} << 31) + 0x10) * 1000, 5, 6, false}));
}

TEST(LibcaerCmp, DecodesAddressesAndVectors) {
  // time (1<<12 | 2) us after time_base; x=5; y=6 ON; vector base y=10 OFF, mask 0b11 -> y 10, 11
  const auto w = words16({0x0001, 0x1002, 0x2005, 0x3000 | 0x0800 | 6, 0x4000 | 10, 0x5003});
  PacketDecoder d;
  EventArray out;
  d.decode(packet(w, "libcaer_cmp", kT0, 1'000'000), out);
  const TimeNs t = 1'000'000 + ((1 << 12) | 2) * 1000;
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0], (Event{t, 5, 6, true}));
  EXPECT_EQ(out[1], (Event{t, 5, 10, false}));
  EXPECT_EQ(out[2], (Event{t, 5, 11, false}));
}

/// A time_base near the end of the 64-bit range (damaged data; found by fuzz_cdr as a signed
/// overflow): event times wrap as upstream's unsigned arithmetic does, for every encoding.
TEST(PacketDecoder, TimesNearTheEndOfTheRangeWrap) {
  const std::uint64_t base = ~std::uint64_t{0} - 999;  // 2^64 - 1000
  PacketDecoder d;
  EventArray out;
  std::vector<std::uint8_t> mono(8);
  const std::uint64_t m = (1ull << 32) | 2000;  // x 1, 2000 ns after time_base
  std::memcpy(mono.data(), &m, 8);
  d.decode(packet(mono, "mono", kT0, base), out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_ns, 1000);
  out.clear();
  d.decode(packet(words16({0x0000, 0x1002, 0x2001, 0x3001}), "libcaer_cmp", kT0, base), out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_ns, 1000);  // 2 us after time_base
  out.clear();
  std::vector<std::uint8_t> caer(8);
  const std::uint32_t data = (1u << 17) | (1u << 2), t_us = 3;
  std::memcpy(caer.data(), &data, 4);
  std::memcpy(caer.data() + 4, &t_us, 4);
  d.decode(packet(caer, "libcaer", kT0, base), out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_ns, 2000);
}

TEST(PacketDecoder, RejectsUnknownEncodingAndBigEndian) {
  PacketDecoder d;
  EventArray out;
  EXPECT_THROW(d.decode(packet({}, "evt2"), out), InputError);
  auto p = packet({}, "evt3");
  p.is_bigendian = true;
  EXPECT_THROW(d.decode(p, out), InputError);
}

}  // namespace
}  // namespace aquaev::io::rosmsg
