/// Live operation without ROS: the overload policy of LiveQueue (merge when behind, bounded
/// reduction that keeps the time surfaces exact, every event accounted for), LiveInput against
/// the offline reader on the same bag (same packets), type checks, lost-message counting, the
/// arrival time of a packet, and SampleStats.

#include <atomic>
#include <filesystem>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/bag_reader.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/ros_messages.hpp"
#include "aquaev/pipeline/live.hpp"
#include "aquaev/representation/time_surface.hpp"

namespace aquaev::pipeline {
namespace {

constexpr TimeNs kMs = 1'000'000;
constexpr int kW = 64, kH = 48;

/// Random events in (t0, t1] on a kW x kH sensor, time ordered.
EventArray random_events(std::mt19937& rng, TimeNs t0, TimeNs t1, int n) {
  std::uniform_int_distribution<TimeNs> t(t0 + 1, t1);
  std::uniform_int_distribution<int> x(0, kW - 1), y(0, kH - 1), p(0, 1);
  EventArray e(static_cast<std::size_t>(n));
  for (auto& ev : e) {
    ev.t_ns = t(rng);
    ev.x = static_cast<std::uint16_t>(x(rng));
    ev.y = static_cast<std::uint16_t>(y(rng));
    ev.polarity = p(rng) == 1;
  }
  std::stable_sort(e.begin(), e.end(),
                   [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; });
  return e;
}

/// Packet k covers ((k-1) 10 ms, k 10 ms] with n events per camera and 10 IMU samples.
StereoEventPacket make_packet(std::mt19937& rng, int k, int n) {
  StereoEventPacket p;
  p.t_ref_ns = k * 10 * kMs;
  p.left = random_events(rng, (k - 1) * 10 * kMs, p.t_ref_ns, n);
  p.right = random_events(rng, (k - 1) * 10 * kMs, p.t_ref_ns, n);
  for (int i = 1; i <= 10; ++i) {
    ImuSample s;
    s.t_ns = (k - 1) * 10 * kMs + i * kMs;
    s.acc = Eigen::Vector3d(0, 0, 9.81);
    p.imu.push_back(s);
  }
  return p;
}

/// Renders three polarity layouts of a surface fed with `events`. The surface's 1 us stamp grid
/// starts at its first event; as in a running pipeline (whose surfaces started long before), both
/// sides of a comparison are first given the same earlier event.
std::vector<cv::Mat> surfaces(const EventArray& events, TimeNs t_ref) {
  std::vector<cv::Mat> out;
  for (auto mode : {representation::PolarityMode::kMerged, representation::PolarityMode::kSigned,
                    representation::PolarityMode::kOn}) {
    representation::TimeSurfaceOptions o;
    o.polarity = mode;
    representation::TimeSurface ts(kW, kH, o);
    ts.update(Event{0, 0, 0, true});
    ts.update(events);
    out.push_back(ts.render(t_ref, 5.0));
  }
  return out;
}

void expect_same_images(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), b[i].size());
    EXPECT_EQ(cv::countNonZero(a[i] != b[i]), 0) << "surface " << i;
  }
}

TEST(LiveQueue, KeepingUpHandsOutEveryPacketAlone) {
  std::mt19937 rng(1);
  LiveQueue q(LiveOptions{}, kW, kH, kW, kH);
  for (int k = 1; k <= 20; ++k) {
    auto p = make_packet(rng, k, 300);
    const auto expected = p;
    q.push(std::move(p), k * 100);
    auto out = q.pop(std::chrono::milliseconds(0));
    ASSERT_TRUE(out);
    EXPECT_EQ(out->merged, 1);
    EXPECT_EQ(out->arrival_ns, k * 100);
    EXPECT_EQ(out->packet, expected);
  }
  const auto s = q.stats();
  EXPECT_EQ(s.frames_out, 20u);
  EXPECT_EQ(s.merged_frames, 0u);
  EXPECT_EQ(s.events_in, s.events_out);
  EXPECT_EQ(s.events_reduced, 0u);
  EXPECT_FALSE(q.pop(std::chrono::milliseconds(1)));  // empty: times out
}

TEST(LiveQueue, FallingBehindMergesEveryWaitingPacket) {
  std::mt19937 rng(2);
  LiveOptions o;
  o.max_waiting_packets = 2;
  LiveQueue q(o, kW, kH, kW, kH);
  std::vector<StereoEventPacket> in;
  const auto push = [&](int from, int to) {
    for (int k = from; k <= to; ++k) {
      in.push_back(make_packet(rng, k, 200));
      q.push(in.back(), k);
    }
  };
  push(1, 2);
  // Two waiting (not more than max_waiting_packets): handed out one by one.
  auto first = q.pop(std::chrono::milliseconds(0));
  ASSERT_TRUE(first);
  EXPECT_EQ(first->merged, 1);
  EXPECT_EQ(first->packet, in[0]);
  push(3, 6);
  // Five waiting (packets 2..6): one merged frame with all of them, in order.
  auto merged = q.pop(std::chrono::milliseconds(0));
  ASSERT_TRUE(merged);
  EXPECT_EQ(merged->merged, 5);
  EXPECT_EQ(merged->arrival_ns, 6);  // the newest packet's last event
  EXPECT_EQ(merged->packet, merge_packets(std::span(in).subspan(1)));
  EXPECT_EQ(merged->packet.t_ref_ns, in.back().t_ref_ns);
  EXPECT_EQ(merged->packet.left.size(), 5u * 200u);
  EXPECT_EQ(merged->packet.imu.size(), 5u * 10u);
  EXPECT_TRUE(std::is_sorted(merged->packet.left.begin(), merged->packet.left.end(),
                             [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; }));
  const auto s = q.stats();
  EXPECT_EQ(s.merged_frames, 1u);
  EXPECT_EQ(s.merged_packets, 5u);
  EXPECT_EQ(s.events_in, s.events_out);
  EXPECT_EQ(s.imu_in, s.imu_out);
  EXPECT_EQ(s.max_packets_queued, 5u);
}

TEST(ReduceToNewest, KeepsTheNewestEventPerPixelAndPolarityAndTheSurfaces) {
  std::mt19937 rng(3);
  EventArray e = random_events(rng, 0, 50 * kMs, 20000);  // ~3 events per pixel and polarity
  e.push_back(Event{50 * kMs, kW + 3, 1, true});          // outside the sensor: kept
  const auto before = surfaces(e, 50 * kMs);
  EventArray r = e;
  std::vector<std::uint8_t> mask;
  const auto removed = reduce_to_newest(r, kW, kH, mask);
  EXPECT_EQ(removed + r.size(), e.size());
  EXPECT_GT(removed, e.size() / 2);
  EXPECT_LE(r.size(), 2u * kW * kH + 1u);
  EXPECT_TRUE(std::is_sorted(r.begin(), r.end(),
                             [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; }));
  EXPECT_EQ(r.back().x, kW + 3);
  EXPECT_TRUE(std::all_of(mask.begin(), mask.end(), [](std::uint8_t m) { return m == 0; }));
  // Each (pixel, polarity) once, with its newest time.
  std::map<std::tuple<int, int, bool>, TimeNs> newest;
  for (const Event& ev : e) {
    auto& t = newest[{ev.x, ev.y, ev.polarity}];
    t = std::max(t, ev.t_ns);
  }
  EXPECT_EQ(r.size(), newest.size());
  for (const Event& ev : r) EXPECT_EQ(ev.t_ns, (newest[{ev.x, ev.y, ev.polarity}]));
  expect_same_images(before, surfaces(r, 50 * kMs));
}

TEST(LiveQueue, TheEventBoundReducesAndKeepsTheSurfacesExact) {
  std::mt19937 rng(4);
  LiveOptions o;
  o.max_queued_events = 5000;  // < 2 x 2 x 64 x 48: forces reductions
  o.max_waiting_packets = 1000;
  LiveQueue q(o, kW, kH, kW, kH);
  EventArray all_left, all_right;
  std::size_t imu = 0;
  for (int k = 1; k <= 40; ++k) {
    auto p = make_packet(rng, k, 1500);
    all_left.insert(all_left.end(), p.left.begin(), p.left.end());
    all_right.insert(all_right.end(), p.right.begin(), p.right.end());
    imu += p.imu.size();
    q.push(std::move(p), k);
    // The bound holds after every push (one reduced packet can hold 2 x W x H per camera).
    EXPECT_LE(q.stats().events_queued, 2u * 2u * kW * kH + 3000u);
  }
  q.close();
  auto out = q.pop(std::chrono::milliseconds(0));
  ASSERT_TRUE(out);
  EXPECT_FALSE(q.pop(std::chrono::milliseconds(0)));
  EXPECT_TRUE(q.closed_and_empty());
  const auto s = q.stats();
  EXPECT_GT(s.reductions, 0u);
  EXPECT_EQ(out->merged, 40);
  EXPECT_EQ(out->packet.imu.size(), imu);  // IMU samples are never reduced
  EXPECT_EQ(s.events_in, all_left.size() + all_right.size());
  EXPECT_EQ(s.events_in, s.events_out + s.events_reduced);
  EXPECT_EQ(out->reduced_events, s.events_reduced);
  // The merged, reduced frame renders the same surfaces as all the events it stands for.
  expect_same_images(surfaces(all_left, 400 * kMs), surfaces(out->packet.left, 400 * kMs));
  expect_same_images(surfaces(all_right, 400 * kMs), surfaces(out->packet.right, 400 * kMs));
}

TEST(LiveQueue, SlowConsumerLosesNothing) {
  LiveOptions o;
  o.max_queued_events = 20000;
  LiveQueue q(o, kW, kH, kW, kH);
  std::atomic<std::uint64_t> pushed{0};
  std::thread producer([&] {
    std::mt19937 rng(5);
    for (int k = 1; k <= 300; ++k) {
      auto p = make_packet(rng, k, 400);
      pushed += p.left.size() + p.right.size();
      q.push(std::move(p), k);
      if (k % 7 == 0) std::this_thread::sleep_for(std::chrono::microseconds(300));
    }
    q.close();
  });
  std::uint64_t frames = 0, events = 0;
  TimeNs last_ref = 0;
  while (auto lp = q.pop(std::chrono::seconds(5))) {
    ++frames;
    events += lp->packet.left.size() + lp->packet.right.size();
    EXPECT_GT(lp->packet.t_ref_ns, last_ref);
    last_ref = lp->packet.t_ref_ns;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // slower than the producer
  }
  producer.join();
  const auto s = q.stats();
  EXPECT_EQ(last_ref, 300 * 10 * kMs);
  EXPECT_EQ(s.events_in, pushed.load());
  EXPECT_EQ(s.events_out, events);
  EXPECT_EQ(s.events_in, s.events_out + s.events_reduced);
  EXPECT_EQ(s.frames_out, frames);
  EXPECT_LT(frames, 300u);  // it fell behind and merged
  EXPECT_GT(s.merged_packets, 0u);
  EXPECT_EQ(s.frames_out - s.merged_frames + s.merged_packets, s.packets_in);
  std::printf("slow consumer: 300 packets -> %llu frames, %llu merged packets, %llu reductions\n",
              static_cast<unsigned long long>(frames),
              static_cast<unsigned long long>(s.merged_packets),
              static_cast<unsigned long long>(s.reductions));
}

/// Every message of a bag fed to a LiveInput (arrival = record time) gives the packets the offline
/// reader gives for the same bag.
std::vector<StereoEventPacket> live_packets(const std::string& bag_path,
                                            const io::SourceOptions& opt, bool has_right,
                                            bool has_imu) {
  LiveOptions lo;
  lo.max_waiting_packets = 1 << 30;  // no merging: one frame per packet
  lo.max_queued_events = std::int64_t{1} << 40;
  LiveQueue q(lo, 2000, 2000, 2000, 2000);
  LiveInput input(opt, has_right, has_imu, q);
  io::BagReader bag(bag_path);
  io::BagMessage m;
  std::vector<StereoEventPacket> out;
  while (bag.next(m)) {
    const auto& c = bag.connections().at(m.conn);
    io::StreamRole role;
    if (c.topic == opt.left_topic) {
      role = io::StreamRole::kLeft;
    } else if (has_right && c.topic == opt.right_topic) {
      role = io::StreamRole::kRight;
    } else if (has_imu && c.topic == opt.imu_topic) {
      role = io::StreamRole::kImu;
    } else {
      continue;
    }
    input.on_message(role, c.type, c.md5, m.data, m.t_ns);
    while (auto lp = q.pop(std::chrono::nanoseconds(0))) out.push_back(std::move(lp->packet));
  }
  input.finish(0);
  while (auto lp = q.pop(std::chrono::nanoseconds(0))) out.push_back(std::move(lp->packet));
  const auto s = input.stats();
  EXPECT_EQ(s.packets_cut, out.size());
  EXPECT_EQ(s.lost_messages, 0u);
  return out;
}

std::vector<StereoEventPacket> offline_packets(const std::string& bag_path,
                                               const io::SourceOptions& opt) {
  auto src = io::open_event_source(bag_path, opt);
  std::vector<StereoEventPacket> out;
  while (auto p = src->next()) out.push_back(std::move(*p));
  return out;
}

TEST(LiveInput, RealEventPacketBagGivesTheOfflinePackets) {
  const std::filesystem::path bag = std::filesystem::path(AQUAEV_SOURCE_DIR) / ".." / "shared" /
                                    "data" / "event_camera_py" / "test_events_1.bag";
  if (!std::filesystem::exists(bag))
    GTEST_SKIP() << bag << " not found (the shared real-data folder beside the repository)";
  io::SourceOptions opt;
  opt.left_topic = "/event_camera/events";
  opt.right_topic = "";
  opt.imu_topic = "";
  opt.gt_topic = "none";
  const auto offline = offline_packets(bag.string(), opt);
  const auto live = live_packets(bag.string(), opt, false, false);
  ASSERT_EQ(live.size(), offline.size());
  std::size_t events = 0;
  for (std::size_t i = 0; i < live.size(); ++i) {
    ASSERT_EQ(live[i], offline[i]) << "packet " << i;
    events += live[i].left.size();
  }
  EXPECT_EQ(events, 343'474u);  // the upstream project's count (218,291 OFF + 125,183 ON)
}

TEST(LiveInput, StereoImuBagGivesTheOfflinePackets) {
  if (!io::bag_support_available()) GTEST_SKIP() << "built without rosbag (no bag writer)";
  const auto dir = std::filesystem::temp_directory_path() /
                   ("aquaev_live_" + std::to_string(std::random_device{}()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "stereo.bag").string();
  std::mt19937 rng(6);
  {
    io::BagWriter w(path);
    const TimeNs t0 = 1'700'000'000 * 1'000'000'000LL;
    for (int k = 1; k <= 60; ++k) {
      auto p = make_packet(rng, k, 500);  // 10 ms messages, 1 kHz IMU
      for (auto* cam : {&p.left, &p.right})
        for (auto& e : *cam) e.t_ns += t0;
      w.write_events("/davis_left/events", t0 + p.t_ref_ns, p.left, kW, kH);
      w.write_events("/davis_right/events", t0 + p.t_ref_ns, p.right, kW, kH);
      for (auto s : p.imu) {
        s.t_ns += t0;
        w.write_imu("/davis_left/imu", s);
      }
    }
    w.close();
  }
  io::SourceOptions opt;
  opt.gt_topic = "none";
  const auto offline = offline_packets(path, opt);
  const auto live = live_packets(path, opt, true, true);
  std::filesystem::remove_all(dir);
  ASSERT_GT(offline.size(), 30u);
  ASSERT_EQ(live.size(), offline.size());
  for (std::size_t i = 0; i < live.size(); ++i) ASSERT_EQ(live[i], offline[i]) << "packet " << i;
}

std::vector<std::uint8_t> event_message(std::uint32_t seq, TimeNs t0, int n) {
  EventArray e;
  for (int i = 0; i < n; ++i)
    e.push_back(Event{t0 + i * 100'000, static_cast<std::uint16_t>(i % kW), 0, true});
  std::vector<std::uint8_t> bytes;
  io::rosmsg::serialize_event_array(bytes, seq, t0, "cam", e, kW, kH);
  return bytes;
}

TEST(LiveInput, RejectsTypesTheReaderDoesNotDecode) {
  LiveQueue q(LiveOptions{}, kW, kH, kW, kH);
  LiveInput input(io::SourceOptions{}, false, false, q);
  const auto bytes = event_message(1, kMs, 10);
  const auto& t = io::rosmsg::dvs_event_array_type();
  EXPECT_NO_THROW(input.on_message(io::StreamRole::kLeft, t.name, t.md5, bytes, 0));
  try {
    input.on_message(io::StreamRole::kLeft, "sensor_msgs/Image", "060021388200f6f0f447d0fcd9c64743",
                     bytes, 0);
    FAIL() << "an image topic as events was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor_msgs/Image"), std::string::npos) << e.what();
  }
  // The right name with another layout (md5) is not decoded either.
  EXPECT_THROW(
      input.on_message(io::StreamRole::kLeft, t.name, "0123456789abcdef0123456789abcdef", bytes, 0),
      InputError);
  const auto& imu = io::rosmsg::imu_type();
  EXPECT_THROW(input.on_message(io::StreamRole::kImu, t.name, t.md5, bytes, 0), InputError);
  EXPECT_THROW(input.on_message(io::StreamRole::kLeft, imu.name, imu.md5, bytes, 0), InputError);
}

TEST(LiveInput, CountsGapsInTheHeaderSequenceAsLostMessages) {
  LiveQueue q(LiveOptions{}, kW, kH, kW, kH);
  io::SourceOptions opt;
  opt.packet_rate_hz = 100.0;
  LiveInput input(opt, false, false, q);
  const auto& t = io::rosmsg::dvs_event_array_type();
  for (std::uint32_t seq : {1u, 2u, 3u, 6u, 7u, 9u}) {
    input.on_message(io::StreamRole::kLeft, t.name, t.md5,
                     event_message(seq, static_cast<TimeNs>(seq) * 10 * kMs, 50), seq);
  }
  // A publisher restart (seq back to 0) is not a loss.
  input.on_message(io::StreamRole::kLeft, t.name, t.md5, event_message(0, 100 * kMs, 50), 10);
  // IMU messages carry a header.seq too: 10, 11, 13 (12 lost).
  const auto& imu = io::rosmsg::imu_type();
  for (std::uint32_t seq : {10u, 11u, 13u}) {
    ImuSample s;
    s.t_ns = 100 * kMs + seq * kMs;
    std::vector<std::uint8_t> bytes;
    io::rosmsg::serialize_imu(bytes, seq, "imu", s);
    input.on_message(io::StreamRole::kImu, imu.name, imu.md5, bytes, 11);
  }
  const auto s = input.stats();
  EXPECT_EQ(s.lost_messages, 4u);  // left 4, 5 and 8; IMU 12
  EXPECT_EQ(s.messages[0], 7u);
  EXPECT_EQ(s.messages[2], 3u);
  EXPECT_EQ(s.events_received, 7u * 50u);
}

TEST(LiveInput, APacketArrivesWithTheMessageHoldingItsLastEvent) {
  LiveOptions lo;
  lo.max_waiting_packets = 100;
  LiveQueue q(lo, kW, kH, kW, kH);
  io::SourceOptions opt;
  opt.packet_rate_hz = 100.0;  // 10 ms packets
  opt.sort_window_ms = 0.0;
  LiveInput input(opt, false, false, q);
  const auto& t = io::rosmsg::dvs_event_array_type();
  // Messages of 25 ms (events every 0.1 ms) arriving at 1000, 2000, 3000, ...
  for (int m = 0; m < 4; ++m) {
    input.on_message(io::StreamRole::kLeft, t.name, t.md5,
                     event_message(static_cast<std::uint32_t>(m + 1), kMs + m * 25 * kMs, 250),
                     1000 * (m + 1));
  }
  input.finish(99'999);
  std::vector<LivePacket> out;
  while (auto lp = q.pop(std::chrono::nanoseconds(0))) out.push_back(std::move(*lp));
  ASSERT_GE(out.size(), 9u);
  // Only what finish() cut is marked as cut at the end (the trailing packets).
  EXPECT_TRUE(out.back().at_end);
  EXPECT_FALSE(out.front().at_end);
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_LE(out[i - 1].at_end, out[i].at_end);
  for (const auto& lp : out) {
    ASSERT_FALSE(lp.packet.left.empty());
    // Message m holds events in [1 + 25 m, 1 + 25 m + 24.9] ms.
    const TimeNs t_last = lp.packet.left.back().t_ns;
    const int m = static_cast<int>((t_last - kMs) / (25 * kMs));
    EXPECT_EQ(lp.arrival_ns, 1000 * (m + 1)) << "packet at " << lp.packet.t_ref_ns;
  }
}

TEST(SampleStats, NearestRankQuantiles) {
  SampleStats s;
  EXPECT_TRUE(std::isnan(s.quantile(0.5)));
  EXPECT_TRUE(s.to_json()["p99"].is_null());
  for (int i = 100; i >= 1; --i) s.add(i);
  EXPECT_EQ(s.quantile(0.5), 50);
  EXPECT_EQ(s.quantile(0.99), 99);
  EXPECT_EQ(s.quantile(1.0), 100);
  EXPECT_EQ(s.quantile(0.0), 1);
  EXPECT_EQ(s.max(), 100);
  EXPECT_EQ(s.to_json()["samples"], 100);
}

}  // namespace
}  // namespace aquaev::pipeline
