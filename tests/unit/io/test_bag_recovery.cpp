/// ROS1 bags cut off (a power loss), never closed, or damaged in the middle: read up to the cut,
/// say so, count the losses. The expected message counts come from an independent walk over the
/// bag's records (uncompressed chunks), not from the reader under test.

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/bag_reader.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

constexpr TimeNs kT0 = 1'700'000'000'000'000'000;
constexpr TimeNs kMs = 1'000'000;
const std::string kRealBag = test::shared_data("event_camera_py/test_events_1.bag");

#define SKIP_WITHOUT_WRITER() \
  if (!bag_support_available()) GTEST_SKIP() << "built without rosbag support (the writer)"

/// 1.2 s of stereo events in 20 ms messages and a 1 kHz IMU, written as a recorder does:
/// five uncompressed chunks.
std::uint64_t write_bag(const std::string& path) {
  BagWriter w(path);
  std::uint64_t n = 0;
  int imu = 0;
  for (int m = 0; m < 60; ++m) {
    EventArray ev;
    for (int i = 0; i < 2000; ++i)
      ev.push_back(Event{kT0 + m * 20 * kMs + 1 + i * 10'000, static_cast<std::uint16_t>(i % 346),
                         static_cast<std::uint16_t>(i % 260), (i & 1) != 0});
    const TimeNs stamp = kT0 + (m + 1) * 20 * kMs;
    for (; kT0 + imu * kMs <= stamp; ++imu, ++n)
      w.write_imu("/davis_left/imu",
                  ImuSample{kT0 + imu * kMs, {0, 0, 9.81}, Eigen::Vector3d::Zero()});
    w.write_events("/davis_left/events", stamp, ev, 346, 260);
    w.write_events("/davis_right/events", stamp, ev, 346, 260);
    n += 2;
  }
  w.close();
  return n;
}

struct Read {
  std::uint64_t messages = 0;
  RecoveryReport recovery;
  bool error = false;
  std::string what;
};
Read read_bag(const std::string& path) {
  Read r;
  try {
    BagReader bag(path);
    BagMessage m;
    TimeNs last = 0;
    while (bag.next(m)) {
      EXPECT_GE(m.t_ns, last);
      last = m.t_ns;
      ++r.messages;
    }
    r.recovery = bag.recovery();
  } catch (const InputError& e) {
    r.error = true;
    r.what = e.what();
  }
  return r;
}

/// The cut points: every chunk start and end +-1, the first messages' ends +-1, 200
/// seeded random ones, and the index.
std::vector<std::size_t> cut_points(const test::BagLayout& l, std::size_t size, unsigned seed) {
  std::set<std::size_t> cuts = {
      0, 5, 13, 14, 100, l.header_end - 1, l.header_end, l.header_end + 1, size - 1, size - 10};
  for (const auto& c : l.chunks) {
    for (std::size_t d : {c.pos - 1, c.pos, c.pos + 1, c.pos + 20, c.end - 1, c.end, c.end + 1})
      cuts.insert(d);
  }
  std::mt19937 rng(seed);
  for (int i = 0; i < 200; ++i) cuts.insert(rng() % size);
  for (std::size_t i = 0; i < 5 && i < l.message_ends.size(); ++i) {
    for (std::size_t d : {l.message_ends[i] - 1, l.message_ends[i], l.message_ends[i] + 1})
      cuts.insert(d);
  }
  return {cuts.begin(), cuts.end()};
}

TEST(BagRecovery, CutAnywhereReadsEveryWholeMessageBeforeTheCut) {
  SKIP_WITHOUT_WRITER();
  test::TempDir dir;
  const std::uint64_t total = write_bag(dir.file("full.bag"));
  const auto bytes = test::slurp(dir.file("full.bag"));
  const test::BagLayout layout = test::bag_layout(bytes);
  ASSERT_EQ(layout.message_ends.size(), total);
  ASSERT_GE(layout.chunks.size(), 4u);
  const auto cuts = cut_points(layout, bytes.size(), 21);
  ASSERT_GT(cuts.size(), 220u);
  int errors = 0, partial = 0;
  for (std::size_t cut : cuts) {
    test::spill(dir.file("cut.bag"), bytes, cut);
    const Read r = read_bag(dir.file("cut.bag"));
    if (cut < layout.header_end) {  // cut inside the bag header: nothing to read
      EXPECT_TRUE(r.error) << "cut at " << cut;
      ++errors;
      continue;
    }
    ASSERT_FALSE(r.error) << "cut at " << cut << ": " << r.what;
    EXPECT_EQ(r.messages, layout.messages_before(cut)) << "cut at " << cut;
    const bool in_data = cut < layout.chunks.back().end;
    EXPECT_TRUE(r.recovery.scanned) << "cut at " << cut;  // the index is always lost or cut
    EXPECT_FALSE(r.recovery.notes.empty());
    const bool inside_chunk =
        std::any_of(layout.chunks.begin(), layout.chunks.end(),
                    [&](const auto& c) { return c.pos < cut && cut < c.end; });
    if (inside_chunk) {
      EXPECT_TRUE(r.recovery.truncated) << "cut at " << cut;
    }
    if (in_data && r.messages < total) ++partial;
  }
  EXPECT_GT(errors, 0);
  EXPECT_GT(partial, 100);
}

TEST(BagRecovery, UnclosedBagReadsCompletelyAndSourceSaysSo) {
  SKIP_WITHOUT_WRITER();
  test::TempDir dir;
  const std::uint64_t total = write_bag(dir.file("full.bag"));
  auto b = test::slurp(dir.file("full.bag"));
  const test::BagLayout layout = test::bag_layout(b);
  // The bag as a recorder leaves it when the power goes: no index section, index_pos 0.
  b.resize(layout.chunks.back().end);
  const std::string key = "index_pos=";
  auto at = std::search(b.begin(), b.end(), key.begin(), key.end());
  ASSERT_NE(at, b.end());
  std::fill(at + 10, at + 18, 0);
  test::spill(dir.file("unclosed.bag"), b, b.size());
  const Read r = read_bag(dir.file("unclosed.bag"));
  EXPECT_EQ(r.messages, total);
  EXPECT_TRUE(r.recovery.scanned);
  EXPECT_FALSE(r.recovery.truncated);
  EXPECT_EQ(r.recovery.damaged_chunks, 0u);

  auto src = open_event_source(dir.file("unclosed.bag"), SourceOptions{});
  const SourceInfo info = src->info();
  ASSERT_FALSE(info.warnings.empty());
  EXPECT_NE(info.warnings[0].find("no index"), std::string::npos) << info.warnings[0];
  EXPECT_TRUE(info.has_right);
  EXPECT_TRUE(info.has_imu);
  std::uint64_t events = 0;
  while (auto p = src->next()) events += p->left.size() + p->right.size();
  EXPECT_EQ(events, 60u * 2 * 2000);

  const InputSummary s = inspect_input(dir.file("unclosed.bag"));
  EXPECT_EQ(s.messages, total);
  EXPECT_TRUE(s.recovery.scanned);
  EXPECT_FALSE(s.recovery.notes.empty());
}

/// A chunk in the middle with a damaged header: skipped with a counted loss, the rest is read;
/// with the index present (lost messages known) and without (found by the scan's resync).
TEST(BagRecovery, DamagedChunkInTheMiddleIsSkippedAndCounted) {
  SKIP_WITHOUT_WRITER();
  test::TempDir dir;
  const std::uint64_t total = write_bag(dir.file("full.bag"));
  const auto bytes = test::slurp(dir.file("full.bag"));
  const test::BagLayout layout = test::bag_layout(bytes);
  const std::size_t k = layout.chunks.size() / 2;
  const auto& victim = layout.chunks[k];
  for (bool indexed : {true, false}) {
    auto b = bytes;
    // Damage the chunk's compression field ("none" -> "nXne") and, for the second variant,
    // drop the index (cut after the last chunk).
    const std::string none = "compression=none";
    auto at =
        std::search(b.begin() + static_cast<std::ptrdiff_t>(victim.pos),
                    b.begin() + static_cast<std::ptrdiff_t>(victim.end), none.begin(), none.end());
    ASSERT_NE(at, b.end());
    at[13] = 'X';
    if (!indexed) b.resize(layout.chunks.back().end);
    test::spill(dir.file("damaged.bag"), b, b.size());
    const Read r = read_bag(dir.file("damaged.bag"));
    ASSERT_FALSE(r.error) << r.what;
    EXPECT_EQ(r.messages, total - victim.messages) << (indexed ? "indexed" : "unindexed");
    EXPECT_EQ(r.recovery.damaged_chunks, 1u);
    if (indexed) {
      EXPECT_EQ(r.recovery.lost_messages, victim.messages);
      EXPECT_FALSE(r.recovery.scanned);
    } else {
      EXPECT_TRUE(r.recovery.scanned);
      // up to the next chunk (the victim's INDEX_DATA records follow it)
      EXPECT_EQ(r.recovery.skipped_bytes, layout.chunks[k + 1].pos - victim.pos);
    }
    // Through a source: the run goes on, the loss is in the stats.
    SourceOptions opt;
    auto src = open_event_source(dir.file("damaged.bag"), opt);
    std::uint64_t events = 0;
    while (auto p = src->next()) events += p->left.size() + p->right.size();
    EXPECT_GT(events, 0u);
    EXPECT_EQ(src->stats().damaged_chunks, 1u);
  }
}

/// The real recording (517 EventPacket messages), cut at 60 points: every whole message before
/// the cut decodes, and the CD counts grow with the cut up to the upstream totals.
TEST(BagRecovery, RealBagCutAtManyPoints) {
  if (!std::filesystem::exists(kRealBag)) GTEST_SKIP() << "real data absent: " << kRealBag;
  const auto bytes = test::slurp(kRealBag);
  const test::BagLayout layout = test::bag_layout(bytes);
  ASSERT_EQ(layout.message_ends.size(), 517u);
  test::TempDir dir;
  std::mt19937 rng(4);
  std::vector<std::size_t> cuts;
  for (int i = 0; i < 60; ++i)
    cuts.push_back(layout.header_end + rng() % (bytes.size() - layout.header_end));
  cuts.push_back(bytes.size() - 1);
  std::sort(cuts.begin(), cuts.end());
  std::uint64_t last_events = 0;
  for (std::size_t cut : cuts) {
    test::spill(dir.file("cut.bag"), bytes, cut);
    const InputSummary s = inspect_input(dir.file("cut.bag"));
    ASSERT_EQ(s.topics.size(), 1u);
    EXPECT_EQ(s.topics[0].messages, layout.messages_before(cut)) << "cut at " << cut;
    EXPECT_GE(s.topics[0].events, last_events);
    last_events = s.topics[0].events;
    EXPECT_FALSE(s.recovery.notes.empty());
  }
  EXPECT_EQ(last_events, 343474u);  // cut inside the index only: everything
}

}  // namespace
}  // namespace aquaev::io
