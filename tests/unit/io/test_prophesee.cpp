/// Prophesee EVT 2.0 / 2.1 / 3.0 decoders and the RAW header: round trips against encoders
/// written from the format descriptions (evt_encode.hpp), block-split invariance, rollovers,
/// triggers, unknown words, and the EVT 3.0 decoder shared with the ROS1 `evt3` path.

#include <random>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/prophesee.hpp"
#include "aquaev/io/ros_messages.hpp"

#include "evt_encode.hpp"

namespace aquaev::io {
namespace {

using prophesee::Encoding;

/// Decodes all of `bytes` in blocks cut at the given sizes (cycled).
EventArray decode(Encoding enc, const std::vector<std::uint8_t>& bytes, DecodeCounts& c,
                  std::vector<std::size_t> blocks = {1 << 20}, std::uint32_t w = 0,
                  std::uint32_t h = 0) {
  prophesee::StreamDecoder d(enc);
  EventArray out;
  const prophesee::Sink sink{&out, w, h, true, &c};
  std::size_t at = 0, k = 0;
  while (at < bytes.size()) {
    const std::size_t n = std::min(blocks[k++ % blocks.size()], bytes.size() - at);
    d.decode({bytes.data() + at, n}, sink);
    at += n;
  }
  return out;
}

std::vector<std::uint8_t> encode(Encoding enc, const EventArray& ev,
                                 const std::vector<test::Trigger>& tr = {}) {
  switch (enc) {
    case Encoding::kEvt2:
      return test::encode_evt2(ev, tr);
    case Encoding::kEvt21:
      return test::encode_evt21(ev, false, tr);
    case Encoding::kEvt21Legacy:
      return test::encode_evt21(ev, true, tr);
    case Encoding::kEvt3:
      return test::encode_evt3(ev, true, tr);
  }
  return {};
}

class EveryEncoding : public ::testing::TestWithParam<Encoding> {};

TEST_P(EveryEncoding, RoundTripsAndCountsPolarities) {
  const EventArray ev = test::make_events(1, 20000, 640, 480);
  const auto bytes = encode(GetParam(), ev);
  DecodeCounts c;
  const EventArray out = decode(GetParam(), bytes, c);
  ASSERT_EQ(out.size(), ev.size());
  EXPECT_EQ(out, ev);
  std::uint64_t on = 0;
  for (const Event& e : ev) on += e.polarity ? 1 : 0;
  EXPECT_EQ(c.on, on);
  EXPECT_EQ(c.off, ev.size() - on);
  EXPECT_EQ(c.unknown_words + c.before_time + c.out_of_bounds + c.triggers, 0u);
}

TEST_P(EveryEncoding, AnyBlockSplitGivesTheSameEvents) {
  const EventArray ev = test::make_events(2, 5000, 1280, 720);
  const auto bytes = encode(GetParam(), ev);
  DecodeCounts c0;
  const EventArray whole = decode(GetParam(), bytes, c0);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<std::size_t> blocks;
    for (int k = 0; k < 7; ++k) blocks.push_back(1 + rng() % 97);  // odd sizes cut words
    DecodeCounts c;
    EXPECT_EQ(decode(GetParam(), bytes, c, blocks), whole) << "trial " << trial;
    EXPECT_EQ(c.on + c.off, c0.on + c0.off);
  }
}

TEST_P(EveryEncoding, CountsTriggersAndDropsOutOfBounds) {
  EventArray ev = test::make_events(3, 3000, 640, 480);
  ev.push_back(Event{ev.back().t_ns + 5000, 700, 10, true});   // x outside 640
  ev.push_back(Event{ev.back().t_ns + 5000, 10, 600, false});  // y outside 480
  const std::vector<test::Trigger> tr = {
      {2000, 0, true}, {2500, 1, false}, {ev.back().t_ns / 1000 + 1, 0, true}};
  DecodeCounts c;
  const EventArray out = decode(GetParam(), encode(GetParam(), ev, tr), c, {4096}, 640, 480);
  EXPECT_EQ(c.triggers, 3u);
  EXPECT_EQ(c.out_of_bounds, 2u);
  EXPECT_EQ(out.size(), ev.size() - 2);
  for (const Event& e : out) EXPECT_TRUE(e.x < 640 && e.y < 480);
}

INSTANTIATE_TEST_SUITE_P(Prophesee, EveryEncoding,
                         ::testing::Values(Encoding::kEvt2, Encoding::kEvt21,
                                           Encoding::kEvt21Legacy, Encoding::kEvt3),
                         [](const auto& param_info) {
                           std::string s = prophesee::to_string(param_info.param);
                           for (char& ch : s)
                             if (ch == '-') ch = '_';
                           return s;
                         });

TEST(Evt3, PlainAddressWordsDecodeLikeVectors) {
  const EventArray ev = test::make_events(4, 4000, 640, 480);
  DecodeCounts a, b;
  EXPECT_EQ(decode(Encoding::kEvt3, test::encode_evt3(ev, false), a),
            decode(Encoding::kEvt3, test::encode_evt3(ev, true), b));
  EXPECT_EQ(a.on + a.off, ev.size());
}

TEST(Evt3, TwentyFourBitRolloverKeepsTimeIncreasing) {
  // 40 s of sparse events: the 24-bit microsecond counter (16.8 s) wraps twice.
  EventArray ev;
  for (int i = 0; i < 400; ++i) {
    ev.push_back(Event{(1000 + static_cast<std::int64_t>(i) * 100'000) * 1000,
                       static_cast<std::uint16_t>(i % 640), static_cast<std::uint16_t>(i % 480),
                       (i % 2) == 0});
  }
  DecodeCounts c;
  const EventArray out = decode(Encoding::kEvt3, test::encode_evt3(ev, false), c);
  ASSERT_EQ(out.size(), ev.size());
  EXPECT_EQ(out, ev);
  EXPECT_GT(out.back().t_ns, std::int64_t{2} * (std::int64_t{1} << 24) * 1000);
}

TEST(Evt2, ThirtyFourBitRolloverOfTimeHigh) {
  // TIME_HIGH at the top of its 28-bit range, then 0: the second event is 2^34 us later.
  std::vector<std::uint8_t> b;
  test::put32(b, 0x80000000u | 0xFFFFFFFu);
  test::put32(b, (1u << 28) | (5u << 22) | (10u << 11) | 20u);  // ON at ts low 5
  test::put32(b, 0x80000000u);
  test::put32(b, (0u << 28) | (7u << 22) | (11u << 11) | 21u);  // OFF at ts low 7
  DecodeCounts c;
  const EventArray out = decode(Encoding::kEvt2, b, c);
  ASSERT_EQ(out.size(), 2u);
  const std::int64_t t0 = ((std::int64_t{0xFFFFFFF} << 6) | 5) * 1000;
  const std::int64_t t1 = ((std::int64_t{1} << 34) | 7) * 1000;
  EXPECT_EQ(out[0], (Event{t0, 10, 20, true}));
  EXPECT_EQ(out[1], (Event{t1, 11, 21, false}));
}

TEST(Evt2, WordsBeforeTheFirstTimeHighAndUnknownCodesAreCounted) {
  std::vector<std::uint8_t> b;
  test::put32(b, (1u << 28) | (1u << 11) | 1u);  // CD before any TIME_HIGH
  test::put32(b, 0x50000000u);                   // code 0x5: not in EVT 2.0
  test::put32(b, 0x80000010u);
  test::put32(b, (1u << 28) | (2u << 11) | 2u);
  DecodeCounts c;
  const EventArray out = decode(Encoding::kEvt2, b, c);
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(c.before_time, 1u);
  EXPECT_EQ(c.unknown_words, 1u);
}

TEST(Evt21, WordOrderIsFoundFromTheData) {
  const EventArray ev = test::make_events(6, 3000, 1280, 720);
  EXPECT_EQ(prophesee::guess_evt21_order(test::encode_evt21(ev, true)), Encoding::kEvt21Legacy);
  EXPECT_EQ(prophesee::guess_evt21_order(test::encode_evt21(ev, false)), Encoding::kEvt21);
}

TEST(Evt3, SharedWithTheRosPathGivesTheSameEventsUpToTheStampOffset) {
  // The same EVT 3.0 words as event_camera_msgs/EventPacket payloads (cut into packets of 4 kB)
  // and as one stream: identical events, shifted by the ROS stamp of the first packet.
  const EventArray ev = test::make_events(7, 30000, 640, 480);
  const auto words = test::encode_evt3(ev, true, {{1500, 0, true}});
  DecodeCounts c;
  const EventArray raw = decode(Encoding::kEvt3, words, c, {4096}, 640, 480);
  rosmsg::PacketDecoder ros;
  EventArray via_ros;
  const TimeNs stamp = 1'675'956'550'318'916'461;
  for (std::size_t at = 0; at < words.size(); at += 4096) {
    rosmsg::EventPacket p;
    p.header.stamp_ns = stamp + static_cast<TimeNs>(at);
    p.width = 640;
    p.height = 480;
    p.encoding = "evt3";
    p.events = std::span<const std::uint8_t>(words).subspan(
        at, std::min<std::size_t>(4096, words.size() - at));
    ros.decode(p, via_ros);
  }
  ASSERT_EQ(via_ros.size(), raw.size());
  const TimeNs offset = via_ros.front().t_ns - raw.front().t_ns;
  EXPECT_EQ(offset, stamp - raw.front().t_ns);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    ASSERT_EQ(via_ros[i].t_ns - raw[i].t_ns, offset) << i;
    ASSERT_EQ(via_ros[i].x, raw[i].x);
    ASSERT_EQ(via_ros[i].y, raw[i].y);
    ASSERT_EQ(via_ros[i].polarity, raw[i].polarity);
  }
  EXPECT_EQ(ros.counts().on, c.on);
  EXPECT_EQ(ros.counts().off, c.off);
  EXPECT_EQ(ros.counts().triggers, 1u);
}

// ---- RAW header ---------------------------------------------------------------------------------
TEST(RawHeader, FormatLineGivesEncodingAndGeometry) {
  const std::string h =
      "% camera_integrator_name Prophesee\n% date 2023-03-29 16:37:46\n% evt 3.0\n"
      "% format EVT3;height=720;width=1280\n% geometry 1280x720\n"
      "% plugin_name hal_plugin_imx636_evk4\n% end\nDATA";
  const auto r = prophesee::parse_raw_header(h);
  EXPECT_EQ(r.encoding, Encoding::kEvt3);
  EXPECT_EQ(r.width, 1280);
  EXPECT_EQ(r.height, 720);
  EXPECT_EQ(r.geometry_source, "format");
  EXPECT_EQ(r.data_offset, h.size() - 4);
  EXPECT_EQ(r.keys.at("plugin_name"), "hal_plugin_imx636_evk4");
}

TEST(RawHeader, Evt21EndiannessAndLegacyEvtLine) {
  auto r = prophesee::parse_raw_header(
      "% format EVT21;endianness=legacy;height=720;width=1280\n% end\n");
  EXPECT_EQ(r.encoding, Encoding::kEvt21Legacy);
  EXPECT_TRUE(r.evt21_order_stated);
  r = prophesee::parse_raw_header("% format EVT21;height=320;width=320\n% end\n");
  EXPECT_EQ(r.encoding, Encoding::kEvt21);
  r = prophesee::parse_raw_header("% evt 2.1\n% geometry 1280x720\n");
  EXPECT_FALSE(r.evt21_order_stated);
  EXPECT_EQ(r.geometry_source, "geometry");
}

TEST(RawHeader, OldHeadersWithoutEndAndSizeFromThePluginName) {
  // No "% end": the data starts at the first line that does not begin with "% ".
  const std::string h =
      "% date 2020-09-14 14:18:29\n% integrator_name Prophesee\n% plugin_name "
      "hal_plugin_gen31_fx3\n"
      "% evt 2.0\n\x01\x02";
  const auto r = prophesee::parse_raw_header(h);
  EXPECT_EQ(r.encoding, Encoding::kEvt2);
  EXPECT_EQ(r.data_offset, h.size() - 2);
  EXPECT_EQ(r.width, 640);
  EXPECT_EQ(r.height, 480);
  EXPECT_EQ(r.geometry_source, "plugin_name hal_plugin_gen31_fx3");
  const auto w = prophesee::parse_raw_header("% evt 3.0\n% width 304\n% height 240\n% end\n");
  EXPECT_EQ(w.width, 304);
  EXPECT_EQ(w.geometry_source, "width/height");
  const auto unknown =
      prophesee::parse_raw_header("% evt 3.0\n% plugin_name hal_plugin_x\n% end\n");
  EXPECT_EQ(unknown.width, 0);
}

TEST(RawHeader, UnsupportedOrMalformedHeadersAreErrors) {
  EXPECT_THROW(prophesee::parse_raw_header("% format HISTO3D;height=480;width=640\n% end\n"),
               InputError);
  EXPECT_THROW(prophesee::parse_raw_header("% evt 4.0\n% end\n"), InputError);
  EXPECT_THROW(prophesee::parse_raw_header("% geometry 12x\n% end\n"), InputError);
  EXPECT_THROW(prophesee::parse_raw_header("% format EVT3;height=-5;width=640\n% end\n"),
               InputError);
  EXPECT_THROW(prophesee::parse_raw_header("% evt 3.0\n% date no newline"), InputError);
  const auto none = prophesee::parse_raw_header("% date 2020\n% end\n");
  EXPECT_FALSE(none.encoding.has_value());
}

}  // namespace
}  // namespace aquaev::io
