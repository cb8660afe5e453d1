/// Hand-written CDR (ROS2) (de)serialisation: exact layouts with alignment, round trips, every
/// truncation an InputError, absurd counts an error and not an allocation.

#include <cstring>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/cdr.hpp"

namespace aquaev::io::cdr {
namespace {

constexpr TimeNs kT0 = 1'744'227'144'744'197'147;

template <class T>
T at(const std::vector<std::uint8_t>& b, std::size_t off) {
  T v;
  std::memcpy(&v, b.data() + off, sizeof v);
  return v;
}

/// The byte layout ROS2 (Fast-CDR) writes: offsets counted after the 4-byte encapsulation header.
TEST(Cdr, EventArrayLayoutHasCdrAlignment) {
  EventArray ev = {{kT0, 1, 2, true}, {kT0 + 5, 345, 259, false}, {kT0 + 7, 3, 4, true}};
  std::vector<std::uint8_t> b;
  serialize_event_array(b, kT0, "cam", ev, 346, 260);
  ASSERT_GE(b.size(), 4u);
  EXPECT_EQ(b[0], 0x00);  // CDR_LE
  EXPECT_EQ(b[1], 0x01);
  // header: sec (4) nsec (4) string "cam\0" (4 + 4) = 16; height 16, width 20, count 24
  EXPECT_EQ(at<std::int32_t>(b, 4 + 0), static_cast<std::int32_t>(kT0 / 1'000'000'000));
  EXPECT_EQ(at<std::uint32_t>(b, 4 + 8), 4u);  // length with NUL
  EXPECT_EQ(std::memcmp(b.data() + 4 + 12, "cam", 4), 0);
  EXPECT_EQ(at<std::uint32_t>(b, 4 + 16), 260u);
  EXPECT_EQ(at<std::uint32_t>(b, 4 + 20), 346u);
  EXPECT_EQ(at<std::uint32_t>(b, 4 + 24), 3u);
  // Event 0 at 28: x, y, sec at 32, nsec 36, polarity 40; event 1 at 42 (2-aligned), its sec at
  // 48 (4-aligned); event 2 at 58, sec at 64: a 16-byte stride after the first 14 bytes.
  EXPECT_EQ(at<std::uint16_t>(b, 4 + 28), 1u);
  EXPECT_EQ(at<std::uint16_t>(b, 4 + 42), 345u);
  EXPECT_EQ(at<std::uint16_t>(b, 4 + 44), 259u);
  EXPECT_EQ(at<std::uint32_t>(b, 4 + 52), static_cast<std::uint32_t>((kT0 + 5) % 1'000'000'000));
  EXPECT_EQ(b[4 + 56], 0);
  EXPECT_EQ(at<std::uint16_t>(b, 4 + 58), 3u);
  EXPECT_EQ(b.size(), 4 + 73u);
  EventArray back;
  const auto info = decode_event_array(b, back);
  EXPECT_EQ(back, ev);
  EXPECT_EQ(info.header.stamp_ns, kT0);
  EXPECT_EQ(info.header.frame_id, "cam");
  EXPECT_EQ(info.width, 346u);
  EXPECT_EQ(info.height, 260u);
}

TEST(Cdr, EventPacketRoundTripAndLayout) {
  const std::vector<std::uint8_t> payload = {1, 2, 3, 4, 5, 6, 7};
  rosmsg::EventPacket p;
  p.header.stamp_ns = kT0;
  p.header.frame_id = "camera";  // 7 bytes with NUL: seq must be 8-aligned after the sizes
  p.height = 260;
  p.width = 346;
  p.seq = 99;
  p.time_base = 123456789;
  p.encoding = "libcaer_cmp";
  p.events = payload;
  std::vector<std::uint8_t> b;
  cdr::serialize_event_packet(b, p);
  // header 8 + 4 + 7 = 19 -> height at 20, width 24, seq 32 (8-aligned), time_base 40
  EXPECT_EQ(at<std::uint32_t>(b, 4 + 20), 260u);
  EXPECT_EQ(at<std::uint64_t>(b, 4 + 32), 99u);
  EXPECT_EQ(at<std::uint64_t>(b, 4 + 40), 123456789u);
  const auto q = parse_event_packet(b);
  EXPECT_EQ(q.header.stamp_ns, kT0);
  EXPECT_EQ(q.header.frame_id, "camera");
  EXPECT_EQ(q.height, 260u);
  EXPECT_EQ(q.width, 346u);
  EXPECT_EQ(q.seq, 99u);
  EXPECT_EQ(q.time_base, 123456789u);
  EXPECT_EQ(q.encoding, "libcaer_cmp");
  EXPECT_FALSE(q.is_bigendian);
  EXPECT_EQ(std::vector<std::uint8_t>(q.events.begin(), q.events.end()), payload);
}

TEST(Cdr, ImuAndPoseRoundTrip) {
  ImuSample s;
  s.t_ns = kT0;
  s.acc = {0.1, -9.8, 3.25};
  s.gyro = {1e-3, -2e-3, 0.5};
  std::vector<std::uint8_t> b;
  serialize_imu(b, "imu_link", s);
  EXPECT_EQ(decode_imu(b), s);
  PoseStamped p;
  p.t_ns = kT0 + 3;
  p.p_w_b = {1, 2, 3};
  p.q_w_b = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
  serialize_pose_stamped(b, "world", p);
  EXPECT_EQ(decode_pose_stamped(b), p);
  // negative ROS2 time (int32 seconds before the epoch) round-trips too
  p.t_ns = -1'500'000'000;
  serialize_pose_stamped(b, "world", p);
  EXPECT_EQ(decode_pose_stamped(b).t_ns, p.t_ns);
}

TEST(Cdr, EveryTruncationThrows) {
  EventArray ev = {{kT0, 1, 2, true}, {kT0 + 5, 3, 4, false}};
  std::vector<std::uint8_t> arr, imu, pose, pkt;
  serialize_event_array(arr, kT0, "f", ev, 10, 10);
  serialize_imu(imu, "f", ImuSample{});
  serialize_pose_stamped(pose, "f",
                         PoseStamped{kT0, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()});
  const std::vector<std::uint8_t> payload = {1, 2, 3, 4};
  rosmsg::EventPacket p;
  p.encoding = "evt3";
  p.events = payload;
  cdr::serialize_event_packet(pkt, p);
  for (std::size_t n = 0; n < arr.size(); ++n) {
    EventArray out;
    EXPECT_THROW(decode_event_array({arr.data(), n}, out), InputError) << n;
  }
  for (std::size_t n = 0; n < imu.size(); ++n)
    EXPECT_THROW(decode_imu({imu.data(), n}), InputError) << n;
  for (std::size_t n = 0; n < pose.size(); ++n)
    EXPECT_THROW(decode_pose_stamped({pose.data(), n}), InputError) << n;
  for (std::size_t n = 0; n < pkt.size(); ++n)
    EXPECT_THROW(parse_event_packet({pkt.data(), n}), InputError) << n;
}

TEST(Cdr, HugeCountIsAnErrorNotAnAllocation) {
  std::vector<std::uint8_t> b;
  serialize_event_array(b, kT0, "f", {}, 10, 10);
  // the event count is the last field: 0xFFFFFFFF events in a 40-byte message
  std::memset(b.data() + b.size() - 4, 0xFF, 4);
  EventArray out;
  EXPECT_THROW(decode_event_array(b, out), InputError);
  EXPECT_EQ(out.capacity(), 0u);
  std::vector<std::uint8_t> pkt;
  rosmsg::EventPacket p;
  p.encoding = "mono";
  cdr::serialize_event_packet(pkt, p);
  std::memset(pkt.data() + pkt.size() - 4, 0xFF, 4);  // uint8[] length
  EXPECT_THROW(parse_event_packet(pkt), InputError);
}

TEST(Cdr, OtherEncapsulationsAreClearErrors) {
  std::vector<std::uint8_t> b;
  serialize_imu(b, "f", ImuSample{});
  b[1] = 0x00;  // CDR big endian
  try {
    decode_imu(b);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("encapsulation"), std::string::npos) << e.what();
  }
}

TEST(Cdr, KindsByRos2Name) {
  EXPECT_EQ(kind_of("event_camera_msgs/msg/EventPacket"), rosmsg::Kind::kEventPacket);
  EXPECT_EQ(kind_of("dvs_msgs/msg/EventArray"), rosmsg::Kind::kEventArray);
  EXPECT_EQ(kind_of("prophesee_event_msgs/msg/EventArray"), rosmsg::Kind::kEventArray);
  EXPECT_EQ(kind_of("sensor_msgs/msg/Imu"), rosmsg::Kind::kImu);
  EXPECT_EQ(kind_of("nav_msgs/msg/Odometry"), rosmsg::Kind::kOdometry);
  EXPECT_EQ(kind_of("sensor_msgs/Imu"), rosmsg::Kind::kUnknown);  // the ROS1 name
  EXPECT_EQ(kind_of("sensor_msgs/msg/Image"), rosmsg::Kind::kUnknown);
}

}  // namespace
}  // namespace aquaev::io::cdr
