/// Prophesee RAW files through open_event_source and inspect_input: every encoding, geometry
/// from the header, triggers, the real EVT 3.0 recording of event_camera_py re-packed as a RAW
/// file (cross-checked against the ROS1 path), and 300 seeded corruptions.

#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "aquaev/io/bag_reader.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"
#include "aquaev/io/ros_messages.hpp"

#include "corruption.hpp"
#include "evt_encode.hpp"
#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

struct Case {
  const char* name;
  std::vector<std::string> header;
  int words;  // 0 evt3, 2 evt2, 21 evt21, 22 evt21 legacy
};

std::vector<std::uint8_t> encode(int words, const EventArray& ev,
                                 const std::vector<test::Trigger>& tr) {
  if (words == 2) return test::encode_evt2(ev, tr);
  if (words == 21) return test::encode_evt21(ev, false, tr);
  if (words == 22) return test::encode_evt21(ev, true, tr);
  return test::encode_evt3(ev, true, tr);
}

EventArray drain_events(const std::string& path, SourceStats* st = nullptr,
                        SourceOptions opt = {}) {
  auto src = open_event_source(path, opt);
  EventArray all;
  while (auto p = src->next()) all.insert(all.end(), p->left.begin(), p->left.end());
  if (st != nullptr) *st = src->stats();
  return all;
}

TEST(RawSource, EveryEncodingReadsBackWithSizeAndTriggers) {
  test::TempDir dir;
  const std::vector<Case> cases = {
      {"evt3", {"evt 3.0", "format EVT3;height=480;width=640", "geometry 640x480"}, 0},
      {"evt2", {"evt 2.0", "plugin_name hal_plugin_gen31_fx3"}, 2},
      {"evt21", {"format EVT21;height=480;width=640"}, 21},
      {"evt21l", {"format EVT21;endianness=legacy;height=480;width=640"}, 22},
      {"evt21g", {"evt 2.1", "geometry 640x480"}, 22},  // word order found from the data
  };
  const EventArray ev = test::make_events(11, 50000, 640, 480);
  const std::vector<test::Trigger> tr = {{5000, 0, true}, {6000, 0, false}, {7000, 1, true}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(std::string(c.name) + ".raw");
    test::write_raw(path, c.header, encode(c.words, ev, tr));
    EXPECT_EQ(detect_format(path), "raw");
    auto src = open_event_source(path, SourceOptions{});
    const SourceInfo info = src->info();
    EXPECT_EQ(info.format, "raw");
    EXPECT_EQ(info.width, 640);
    EXPECT_EQ(info.height, 480);
    EXPECT_FALSE(info.has_right);
    EXPECT_FALSE(info.has_imu);
    EXPECT_EQ(info.t_begin_ns, ev.front().t_ns);
    EXPECT_NE(info.summary.find("monocular"), std::string::npos) << info.summary;
    SourceStats st;
    const EventArray got = drain_events(path, &st);
    EXPECT_EQ(got, ev);
    EXPECT_EQ(st.triggers, 3u);
    EXPECT_EQ(st.skipped_words + st.skipped_bytes + st.dropped_late_events, 0u);
    const InputSummary s = inspect_input(path);
    ASSERT_EQ(s.topics.size(), 1u);
    EXPECT_EQ(s.format, "raw");
    EXPECT_EQ(s.topics[0].events, ev.size());
    EXPECT_EQ(s.topics[0].triggers, 3u);
    EXPECT_EQ(s.topics[0].width, 640);
    EXPECT_EQ(s.t_begin_ns, ev.front().t_ns);
    EXPECT_EQ(s.t_end_ns, ev.back().t_ns);
  }
}

TEST(RawSource, WithoutGeometryTheSizeIsUnknownAndInspectShowsTheExtent) {
  test::TempDir dir;
  const EventArray ev = test::make_events(12, 2000, 300, 200);
  test::write_raw(dir.file("a.raw"), {"evt 3.0"}, test::encode_evt3(ev, false));
  auto src = open_event_source(dir.file("a.raw"), SourceOptions{});
  EXPECT_EQ(src->info().width, 0);
  const InputSummary s = inspect_input(dir.file("a.raw"));
  EXPECT_LE(s.topics[0].width, 300);
  EXPECT_GT(s.topics[0].width, 250);
  EXPECT_FALSE(s.notes.empty());
}

TEST(RawSource, HeaderWithoutEncodingIsAClearError) {
  test::TempDir dir;
  test::write_raw(dir.file("a.raw"), {"date 2020", "format EVT3;height=480;width=640"}, {});
  EXPECT_NO_THROW(open_event_source(dir.file("a.raw"), SourceOptions{}));
  test::write_raw(dir.file("b.raw"), {"date 2020", "serial_number 1"}, {1, 2, 3, 4});
  // not detected as RAW without an evt / format line ...
  EXPECT_THROW(detect_format(dir.file("b.raw")), InputError);
  // ... and forced, it says what is missing
  SourceOptions o;
  o.format = "raw";
  try {
    open_event_source(dir.file("b.raw"), o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no event encoding"), std::string::npos) << e.what();
  }
}

// The real EVT 3.0 recording (event_camera_py/test_events_1.bag): its EventPacket payloads
// concatenated are the camera's word stream, i.e. what a RAW file holds.
TEST(RawSource, RealEvt3RecordingRepackedAsRawMatchesTheRosPath) {
  const std::string bag = test::shared_data("event_camera_py/test_events_1.bag");
  if (!std::filesystem::exists(bag)) GTEST_SKIP() << "real data absent: " << bag;
  test::TempDir dir;
  const std::string raw = dir.file("real.raw");
  EventArray via_ros;
  rosmsg::PacketDecoder ros;
  {
    std::ofstream out(raw, std::ios::binary);
    out << "% evt 3.0\n% format EVT3;height=480;width=640\n% end\n";
    BagReader r(bag);
    BagMessage m;
    while (r.next(m)) {
      const auto p = rosmsg::parse_event_packet(m.data);
      ASSERT_EQ(p.encoding, "evt3");
      ASSERT_EQ(p.events.size() % 2, 0u);
      out.write(reinterpret_cast<const char*>(p.events.data()),
                static_cast<std::streamsize>(p.events.size()));
      ros.decode(p, via_ros);
    }
  }
  const InputSummary s = inspect_input(raw);
  ASSERT_EQ(s.topics.size(), 1u);
  EXPECT_EQ(s.topics[0].on, 125183u);  // the upstream project's expected counts
  EXPECT_EQ(s.topics[0].off, 218291u);
  EXPECT_EQ(s.topics[0].triggers, ros.counts().triggers);
  EXPECT_EQ(s.topics[0].triggers, 4157u);
  SourceStats st;
  const EventArray got = drain_events(raw, &st);
  ASSERT_EQ(got.size(), via_ros.size());
  // Packets re-sort within the window; compare the multisets through sorted copies.
  auto key = [](const Event& e) { return std::tuple(e.t_ns, e.x, e.y, e.polarity); };
  EventArray a = got, b = via_ros;
  const TimeNs offset = b.front().t_ns - a.front().t_ns;
  for (Event& e : b) e.t_ns -= offset;
  std::stable_sort(a.begin(), a.end(),
                   [&](const Event& l, const Event& r) { return key(l) < key(r); });
  std::stable_sort(b.begin(), b.end(),
                   [&](const Event& l, const Event& r) { return key(l) < key(r); });
  EXPECT_EQ(a, b);
  EXPECT_EQ(st.triggers, 4157u);
}

// ---- corruption ---------------------------------------------------------------------------------
class RawCorruption : public ::testing::Test {
 protected:
  void SetUp() override {
    ev_ = test::make_events(21, 20000, 640, 480);
    header_ = "% evt 3.0\n% format EVT3;height=480;width=640\n% end\n";
    const auto words = test::encode_evt3(ev_, true, {{3000, 0, true}});
    bytes_.assign(header_.begin(), header_.end());
    bytes_.insert(bytes_.end(), words.begin(), words.end());
  }
  EventArray ev_;
  std::string header_;
  std::vector<char> bytes_;
  test::TempDir dir_;
};

TEST_F(RawCorruption, HundredTruncationsGiveAnErrorOrAPartialReadWithCountedLoss) {
  std::mt19937 rng(101);
  int errors = 0, partial = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const auto b = test::truncated(bytes_, rng);
    test::spill(dir_.file("t.raw"), b, b.size());
    const test::Outcome o = test::drain(dir_.file("t.raw"));
    EXPECT_LE(o.events, ev_.size()) << "trial " << trial;
    if (o.error) {
      ++errors;
      EXPECT_LT(b.size(), header_.size()) << o.what;  // only a cut header is an error
      continue;
    }
    ++partial;
    // an odd cut inside the 16-bit words leaves one byte, counted
    if (b.size() >= header_.size()) {
      EXPECT_EQ(o.stats.skipped_bytes, (b.size() - header_.size()) % 2) << "trial " << trial;
    }
  }
  EXPECT_GT(partial, 80);
  std::printf("RAW truncations: %d errors, %d partial reads\n", errors, partial);
}

TEST_F(RawCorruption, HundredByteFlipsGiveAnErrorOrCountedDamage) {
  std::mt19937 rng(202);
  int errors = 0, fine = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const auto b = test::flipped(bytes_, rng);
    test::spill(dir_.file("f.raw"), b, b.size());
    const test::Outcome o = test::drain(dir_.file("f.raw"));
    if (o.error) {
      ++errors;
      continue;
    }
    ++fine;
    // at most 12 events per 16-bit word: nothing is invented beyond what the bytes can hold
    EXPECT_LE(o.events, 6 * b.size()) << "trial " << trial;
  }
  std::printf("RAW byte flips: %d errors, %d reads\n", errors, fine);
  EXPECT_EQ(errors + fine, 100);
}

TEST_F(RawCorruption, HundredAbsurdHeaderLengthsAreErrors) {
  // RAW files carry no length fields; what can be absurd is the header: sizes beyond any
  // sensor, a line that never ends, a header longer than 1 MiB.
  std::mt19937 rng(303);
  int errors = 0;
  for (int trial = 0; trial < 100; ++trial) {
    std::string h;
    switch (trial % 4) {
      case 0:
        h = "% evt 3.0\n% geometry " + std::to_string(65537 + rng()) + "x" + std::to_string(rng()) +
            "\n% end\n";
        break;
      case 1:
        h = "% evt 3.0\n% format EVT3;height=" + std::to_string(rng()) + "99999;width=640\n% end\n";
        break;
      case 2:
        h = "% evt 3.0\n% date " + std::string(1 + (1 << 20) + rng() % 4096, 'x');  // no newline
        break;
      default: {
        h = "% evt 3.0\n";
        while (h.size() < (1 << 20) + 100) h += "% key_" + std::to_string(rng()) + " v\n";
        h += "% end\n";
      }
    }
    std::vector<char> b(h.begin(), h.end());
    b.insert(b.end(), bytes_.begin() + static_cast<std::ptrdiff_t>(header_.size()), bytes_.end());
    test::spill(dir_.file("h.raw"), b, b.size());
    SourceOptions o;
    o.format = "raw";
    const test::Outcome out = test::drain(dir_.file("h.raw"), o);
    EXPECT_TRUE(out.error) << "trial " << trial;
    EXPECT_TRUE(out.inspect_error) << "trial " << trial;
    errors += out.error ? 1 : 0;
  }
  EXPECT_EQ(errors, 100);
}

}  // namespace
}  // namespace aquaev::io
