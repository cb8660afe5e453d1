/// AEDAT 4.0: the real DAVIS346 recording of aestream (counts from an independent parser, see
/// ../shared/data/README.md), files written by the test writer (none / LZ4 / Zstandard, with
/// and without data table), malformed headers, and 300 seeded corruptions.

#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "aquaev/io/aedat4.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "aedat4_writer.hpp"
#include "corruption.hpp"
#include "evt_encode.hpp"
#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

const std::string kDavis = test::shared_data("aestream/davis.aedat4");
#define SKIP_WITHOUT_DAVIS() \
  if (!std::filesystem::exists(kDavis)) GTEST_SKIP() << "real data absent: " << kDavis

const TopicSummary* topic_of_type(const InputSummary& s, const std::string& type) {
  for (const auto& t : s.topics) {
    if (t.type == type) return &t;
  }
  return nullptr;
}

TEST(Aedat4Real, InspectGivesTheCountsOfTheReadme) {
  SKIP_WITHOUT_DAVIS();
  EXPECT_EQ(detect_format(kDavis), "aedat4");
  const InputSummary s = inspect_input(kDavis);
  EXPECT_EQ(s.format, "aedat4");
  ASSERT_EQ(s.topics.size(), 4u);
  const TopicSummary* ev = topic_of_type(s, "aedat4/EVTS");
  const TopicSummary* imu = topic_of_type(s, "aedat4/IMUS");
  const TopicSummary* trig = topic_of_type(s, "aedat4/TRIG");
  const TopicSummary* frames = topic_of_type(s, "aedat4/FRME");
  ASSERT_TRUE(ev && imu && trig && frames);
  EXPECT_EQ(ev->events, 117667u);
  EXPECT_EQ(ev->on + ev->off, 117667u);
  EXPECT_EQ(ev->width, 346);
  EXPECT_EQ(ev->height, 260);
  EXPECT_EQ(ev->out_of_bounds, 0u);
  EXPECT_EQ(imu->messages, 130u);
  EXPECT_EQ(trig->triggers, 15u);
  EXPECT_EQ(frames->messages, 3u);
  EXPECT_NEAR(static_cast<double>(s.t_end_ns - s.t_begin_ns) * 1e-9, 0.13, 0.01);
  EXPECT_TRUE(s.notes.empty()) << s.notes.front();
}

TEST(Aedat4Real, ReaderAgreesWithTheDataTable) {
  SKIP_WITHOUT_DAVIS();
  aedat4::Reader r(kDavis);
  EXPECT_TRUE(r.has_table());
  EXPECT_EQ(r.compression(), aedat4::Compression::kLz4);
  ASSERT_EQ(r.streams().size(), 4u);
  EXPECT_EQ(r.streams()[0].type, "EVTS");
  EXPECT_EQ(r.streams()[0].name, "events");
  EXPECT_EQ(r.streams()[0].source, "DAVIS346_00000104");
  EXPECT_EQ(r.table_counts(0).second, 117667u);
  EXPECT_EQ(r.table_counts(2).second, 130u);
  EXPECT_EQ(r.table_counts(3).second, 15u);
  std::uint64_t events = 0;
  aedat4::Packet p;
  TimeNs t_min = std::numeric_limits<TimeNs>::max(), t_max = 0;
  while (r.next(p)) {
    events += p.events.size();
    if (p.stream_id == 0 && p.has_time) {
      t_min = std::min(t_min, p.t_first_ns);
      t_max = std::max(t_max, p.t_last_ns);
    }
  }
  EXPECT_EQ(events, 117667u);
  const auto span = r.table_span(0);
  ASSERT_TRUE(span.has_value());
  EXPECT_EQ(span->first, t_min);
  EXPECT_EQ(span->second, t_max);
  EXPECT_EQ(r.truncated_bytes(), 0u);
}

TEST(Aedat4Real, SourceDeliversEventsAndImuInSiUnits) {
  SKIP_WITHOUT_DAVIS();
  auto src = open_event_source(kDavis, SourceOptions{});
  const SourceInfo info = src->info();
  EXPECT_EQ(info.format, "aedat4");
  EXPECT_EQ(info.width, 346);
  EXPECT_EQ(info.height, 260);
  EXPECT_TRUE(info.has_imu);
  EXPECT_FALSE(info.has_right);
  EXPECT_NE(info.summary.find("monocular"), std::string::npos) << info.summary;
  std::uint64_t events = 0;
  std::vector<ImuSample> imu;
  TimeNs prev = std::numeric_limits<TimeNs>::min();
  while (auto p = src->next()) {
    events += p->left.size();
    for (const Event& e : p->left) {
      EXPECT_GE(e.t_ns, prev);
      prev = e.t_ns;
    }
    imu.insert(imu.end(), p->imu.begin(), p->imu.end());
  }
  EXPECT_EQ(events, 117667u);
  ASSERT_EQ(imu.size(), 130u);
  const SourceStats st = src->stats();
  EXPECT_EQ(st.triggers, 15u);
  EXPECT_EQ(st.dropped_late_events + st.dropped_out_of_bounds + st.skipped_words, 0u);
  // The camera lay still: |acc| ~ 1 g in m/s^2 (DV stores g), small rates in rad/s (DV: deg/s).
  // First sample (independent parser): acc (-0.0604, -0.9912, -0.0974) g, gyro (6.45, 2.58,
  // -0.168) deg/s.
  EXPECT_NEAR(imu[0].acc.y(), -0.9912109375 * aedat4::kStandardGravity, 1e-9);
  EXPECT_NEAR(imu[0].gyro.x(), 6.454467296600342 * std::numbers::pi / 180.0, 1e-9);
  for (const ImuSample& s : imu) {
    EXPECT_NEAR(s.acc.norm(), 9.8, 0.3);
    EXPECT_LT(s.gyro.norm(), 0.5);
  }
}

// ---- written files ------------------------------------------------------------------------------
std::vector<test::DvStream> davis_streams() {
  return {{0, "EVTS", "events", 346, 260},
          {1, "FRME", "frames", 346, 260},
          {2, "IMUS", "imu", 0, 0},
          {3, "TRIG", "triggers", 0, 0}};
}

struct Written {
  EventArray events;
  std::vector<test::DvImu> imu;
  std::size_t triggers = 0;
};

/// 20 packets: events in 10 ms packets (the last one takes the rest), IMU at 1 kHz in 10 ms
/// packets, a trigger per 50 ms, one frame packet.
Written write_file(const std::string& path, test::Compress c, bool with_table = true) {
  test::Aedat4Builder b(davis_streams(), c);
  Written w;
  const std::int64_t t0_us = 1'633'953'690'975'950;
  w.events = test::make_events(31, 40000, 346, 260, t0_us, 2e5);
  std::size_t k = 0;
  for (int pkt = 0; pkt < 20; ++pkt) {
    const std::int64_t t_end = t0_us + (pkt + 1) * 10'000;
    EventArray part;
    while (k < w.events.size() && (pkt == 19 || w.events[k].t_ns / 1000 < t_end))
      part.push_back(w.events[k++]);
    b.events(0, part);
    std::vector<test::DvImu> imu;
    for (int i = 0; i < 10; ++i) {
      test::DvImu s;
      s.t_us = t0_us + pkt * 10'000 + i * 1000;
      s.acc_g[2] = -1.0f;
      s.gyro_dps[0] = 1.0f + 0.01f * static_cast<float>(i);
      imu.push_back(s);
    }
    b.imu(2, imu);
    w.imu.insert(w.imu.end(), imu.begin(), imu.end());
    if (pkt % 5 == 0) {
      b.triggers(3, {t0_us + pkt * 10'000 + 5});
      ++w.triggers;
    }
    if (pkt == 3) b.raw_packet(1, std::vector<std::uint8_t>(100, 0xAB));  // a frame: skipped
  }
  b.write(path, with_table);
  return w;
}

class Aedat4Written : public ::testing::TestWithParam<test::Compress> {};

TEST_P(Aedat4Written, RoundTripsEventsImuAndTriggers) {
  test::TempDir dir;
  const std::string path = dir.file("w.aedat4");
  const Written w = write_file(path, GetParam());
  auto src = open_event_source(path, SourceOptions{});
  EXPECT_TRUE(src->info().has_imu);
  EXPECT_EQ(src->info().t_begin_ns, w.events.front().t_ns);
  EXPECT_EQ(src->info().t_end_ns, w.events.back().t_ns);  // from the data table
  EventArray got;
  std::vector<ImuSample> imu;
  while (auto p = src->next()) {
    got.insert(got.end(), p->left.begin(), p->left.end());
    imu.insert(imu.end(), p->imu.begin(), p->imu.end());
  }
  EXPECT_EQ(got, w.events);
  ASSERT_EQ(imu.size(), w.imu.size());
  for (std::size_t i = 0; i < imu.size(); ++i) {
    EXPECT_EQ(imu[i].t_ns, w.imu[i].t_us * 1000);
    EXPECT_NEAR(imu[i].acc.z(), -aedat4::kStandardGravity, 1e-6);
    EXPECT_NEAR(imu[i].gyro.x(),
                static_cast<double>(w.imu[i].gyro_dps[0]) * std::numbers::pi / 180.0, 1e-7);
  }
  EXPECT_EQ(src->stats().triggers, w.triggers);
  const InputSummary s = inspect_input(path);
  const TopicSummary* frames = topic_of_type(s, "aedat4/FRME");
  const TopicSummary* trig = topic_of_type(s, "aedat4/TRIG");
  const TopicSummary* imus = topic_of_type(s, "aedat4/IMUS");
  ASSERT_TRUE(frames != nullptr && trig != nullptr && imus != nullptr);
  EXPECT_EQ(frames->messages, 1u);
  EXPECT_EQ(trig->triggers, w.triggers);
  EXPECT_EQ(imus->messages, w.imu.size());
}

INSTANTIATE_TEST_SUITE_P(Compression, Aedat4Written,
                         ::testing::Values(test::Compress::kNone, test::Compress::kLz4,
                                           test::Compress::kZstd),
                         [](const auto& param_info) {
                           return std::string(aedat4::to_string(static_cast<aedat4::Compression>(
                               static_cast<int>(param_info.param))));
                         });

TEST(Aedat4, UnclosedRecordingIsReadToItsLastCompletePacket) {
  test::TempDir dir;
  const std::string path = dir.file("open.aedat4");
  const Written w = write_file(path, test::Compress::kLz4, /*with_table=*/false);
  auto bytes = test::slurp(path);
  const std::size_t cut = bytes.size() - 37;  // inside the last packet
  test::spill(path, bytes, cut);
  const test::Outcome o = test::drain(path);
  ASSERT_FALSE(o.error) << o.what;
  EXPECT_GT(o.events, w.events.size() / 2);
  EXPECT_LT(o.events, w.events.size() + 1);
  EXPECT_GT(o.stats.skipped_bytes, 0u);
  const InputSummary s = inspect_input(path);
  ASSERT_FALSE(s.notes.empty());
  EXPECT_NE(s.notes.front().find("ends inside a packet"), std::string::npos) << s.notes.front();
}

TEST(Aedat4, StreamsAreChosenByNameOrIdAndMissingOnesAreErrors) {
  test::TempDir dir;
  const std::string path = dir.file("w.aedat4");
  write_file(path, test::Compress::kNone);
  SourceOptions o;
  o.left_topic = "events";
  EXPECT_NO_THROW(open_event_source(path, o));
  o.left_topic = "0";
  EXPECT_NO_THROW(open_event_source(path, o));
  o.left_topic = "imu";
  EXPECT_THROW(open_event_source(path, o), InputError);  // not an event stream
  o.left_topic = "nope";
  try {
    open_event_source(path, o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("3 'triggers' (TRIG)"), std::string::npos) << e.what();
  }
  o = SourceOptions{};
  o.imu_topic = "";
  EXPECT_FALSE(open_event_source(path, o)->info().has_imu);
}

TEST(Aedat4, MalformedInfoNodesAreErrors) {
  EXPECT_THROW(
      aedat4::parse_info_node("<dv><node name=\"outInfo\" path=\"/a/outInfo/\"><node name=\"x\" "
                              "path=\"/a/outInfo/x/\"><attr key=\"typeIdentifier\" "
                              "type=\"string\">EVTS</attr></node></node></dv>"),
      InputError);  // id not an integer
  EXPECT_THROW(aedat4::parse_info_node("<dv><node name=\"outInfo\" path=\"/a/outInfo/\"><node "
                                       "name=\"0\" path=\"/a/outInfo/0/\"></node></node></dv>"),
               InputError);  // no typeIdentifier
  const auto s =
      aedat4::parse_info_node(test::Aedat4Builder(davis_streams(), test::Compress::kNone).xml());
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].width, 346);
  EXPECT_EQ(s[2].type, "IMUS");
}

TEST(Aedat4, PacketOfAnotherTypeThanItsStreamIsAnError) {
  const auto body = test::imu_packet({test::DvImu{}});
  aedat4::Packet p;
  EXPECT_THROW(aedat4::decode_packet("EVTS", body, p), InputError);
  EXPECT_NO_THROW(aedat4::decode_packet("IMUS", body, p));
  EXPECT_EQ(p.imu.size(), 1u);
}

// ---- corruption ---------------------------------------------------------------------------------
class Aedat4Corruption : public ::testing::TestWithParam<test::Compress> {
 protected:
  void SetUp() override {
    w_ = write_file(dir_.file("ok.aedat4"), GetParam());
    bytes_ = test::slurp(dir_.file("ok.aedat4"));
    packets_end_ = aedat4::Reader(dir_.file("ok.aedat4")).packets_end();
  }
  test::TempDir dir_;
  Written w_;
  std::vector<char> bytes_;
  std::uint64_t packets_end_ = 0;
};

TEST_P(Aedat4Corruption, HundredTruncationsGiveAnErrorOrAPartialReadWithCountedLoss) {
  std::mt19937 rng(404);
  int errors = 0, partial = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const auto b = test::truncated(bytes_, rng);
    test::spill(dir_.file("t.aedat4"), b, b.size());
    const test::Outcome o = test::drain(dir_.file("t.aedat4"));
    EXPECT_LE(o.events, w_.events.size());
    if (o.error) {
      ++errors;
      continue;
    }
    ++partial;
    // A cut before the data table: packets are read to the cut, a cut packet is counted. A cut
    // inside the table loses only the table (every packet is read).
    if (b.size() < packets_end_) {
      EXPECT_TRUE(o.stats.skipped_bytes > 0 || o.events < w_.events.size()) << trial;
    } else {
      EXPECT_EQ(o.events, w_.events.size()) << trial;
    }
  }
  std::printf("AEDAT4 (%s) truncations: %d errors, %d partial reads\n",
              aedat4::to_string(static_cast<aedat4::Compression>(static_cast<int>(GetParam()))),
              errors, partial);
  EXPECT_GT(partial, 80);
}

TEST_P(Aedat4Corruption, HundredByteFlipsGiveAnErrorOrBoundedData) {
  std::mt19937 rng(505);
  int errors = 0, fine = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const auto b = test::flipped(bytes_, rng);
    test::spill(dir_.file("f.aedat4"), b, b.size());
    const test::Outcome o = test::drain(dir_.file("f.aedat4"));
    if (o.error) {
      ++errors;
      continue;
    }
    ++fine;
    // a packet holds at most (its decompressed size / 16) events, itself capped
    EXPECT_LE(o.events, w_.events.size() + aedat4::kMaxPacketBytes / 16);
  }
  std::printf("AEDAT4 (%s) byte flips: %d errors, %d reads\n",
              aedat4::to_string(static_cast<aedat4::Compression>(static_cast<int>(GetParam()))),
              errors, fine);
  EXPECT_GT(errors, 0);
}

TEST_P(Aedat4Corruption, HundredAbsurdLengthsAreErrors) {
  // Length and offset fields set to absurd values: the header size, packet sizes, and (in
  // uncompressed files) FlatBuffer offsets and vector counts.
  std::mt19937 rng(606);
  const std::int32_t header_n = [&] {
    std::int32_t n;
    std::memcpy(&n, bytes_.data() + 14, 4);
    return n;
  }();
  const std::size_t first_packet = 18 + static_cast<std::size_t>(header_n);
  int errors = 0;
  for (int trial = 0; trial < 100; ++trial) {
    auto b = bytes_;
    const std::uint32_t absurd[] = {0x7FFFFFFFu, 0x80000000u, 0xFFFFFFFFu, 0xFFFFFFF0u,
                                    static_cast<std::uint32_t>(b.size() + 1 + rng() % 1000)};
    const std::uint32_t v = absurd[rng() % 5];
    std::size_t at = 0;
    switch (trial % 3) {
      case 0:  // the IOHeader size
        at = 14;
        break;
      case 1:  // the size field of the first packet
        at = first_packet + 4;
        break;
      default:  // the FlatBuffer size prefix or root offset of the first packet's body
        at = first_packet + 8 + 4 * (rng() % 2);
        if (GetParam() != test::Compress::kNone) at = first_packet + 4;
    }
    std::memcpy(b.data() + at, &v, 4);
    test::spill(dir_.file("a.aedat4"), b, b.size());
    const test::Outcome o = test::drain(dir_.file("a.aedat4"));
    EXPECT_TRUE(o.error || o.stats.skipped_bytes > 0) << "trial " << trial << " at " << at;
    errors += o.error ? 1 : 0;
    EXPECT_LE(o.events, w_.events.size());
  }
  std::printf("AEDAT4 absurd lengths: %d errors of 100\n", errors);
}

INSTANTIATE_TEST_SUITE_P(Compression, Aedat4Corruption,
                         ::testing::Values(test::Compress::kNone, test::Compress::kLz4,
                                           test::Compress::kZstd),
                         [](const auto& param_info) {
                           return std::string(aedat4::to_string(static_cast<aedat4::Compression>(
                               static_cast<int>(param_info.param))));
                         });

}  // namespace
}  // namespace aquaev::io
