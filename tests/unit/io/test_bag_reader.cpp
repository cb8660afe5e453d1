/// io::BagReader, the streaming ROS bag v2.0 reader: record-time order, every message once, at
/// most two chunks held for a bag recorded in time order, clear errors for unclosed and cut bags.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/bag_reader.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/ros_messages.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

constexpr TimeNs kT0 = 1'700'000'000'000'000'000;
constexpr TimeNs kMs = 1'000'000;

#define SKIP_WITHOUT_WRITER() \
  if (!bag_support_available()) GTEST_SKIP() << "built without rosbag support (the writer)"

/// 1 s of stereo events (12k per 30 ms message per camera, ~10 MB: a dozen 768 kB chunks) and
/// 1 kHz IMU, interleaved in time as a recorder writes them. Returns the message count.
std::uint64_t write_long(const std::string& path, int per_message = 12'000) {
  BagWriter w(path);
  std::uint64_t messages = 0;
  int imu = 0;
  for (int m = 0; m < 33; ++m) {
    EventArray ev;
    for (int i = 0; i < per_message; ++i) {
      ev.push_back(Event{kT0 + m * 30 * kMs + 1 + i * (30 * kMs / per_message),
                         static_cast<std::uint16_t>(i % 346), static_cast<std::uint16_t>(i % 260),
                         (i & 1) != 0});
    }
    const TimeNs stamp = kT0 + (m + 1) * 30 * kMs;
    for (; kT0 + imu * kMs <= stamp; ++imu, ++messages)
      w.write_imu("/davis_left/imu",
                  ImuSample{kT0 + imu * kMs, {0, 0, 9.81}, Eigen::Vector3d::Zero()});
    w.write_events("/davis_left/events", stamp, ev, 346, 260);
    w.write_events("/davis_right/events", stamp, ev, 346, 260);
    messages += 2;
  }
  w.close();
  return messages;
}

using test::slurp;
using test::spill;

std::string error_of(const std::string& path) {
  try {
    BagReader r(path);
    BagMessage m;
    while (r.next(m)) {
    }
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(BagReader, RecordOrderEveryMessageTwoChunksAtMost) {
  SKIP_WITHOUT_WRITER();
  test::TempDir dir;
  const std::uint64_t total = write_long(dir.file("long.bag"));
  BagReader r(dir.file("long.bag"));
  ASSERT_GE(r.chunk_count(), 8u);
  std::map<std::string, std::uint64_t> listed, seen;
  std::map<std::uint32_t, std::string> topic_of;
  for (const auto& [id, c] : r.connections()) {
    listed[c.topic] += c.messages;
    topic_of[id] = c.topic;
  }
  EXPECT_EQ(listed.size(), 3u);
  BagMessage m;
  TimeNs last = 0;
  std::uint64_t events = 0, n = 0;
  while (r.next(m)) {
    EXPECT_GE(m.t_ns, last);
    last = m.t_ns;
    ++seen[topic_of.at(m.conn)];
    ++n;
    if (topic_of.at(m.conn) == "/davis_left/events") {
      EventArray ev;
      rosmsg::decode_event_array(m.data, ev);
      events += ev.size();
    }
  }
  EXPECT_EQ(n, total);
  EXPECT_EQ(seen, listed);
  EXPECT_EQ(events, 33u * 12'000u);
  EXPECT_EQ(r.begin_ns(), kT0);
  EXPECT_EQ(r.end_ns(), kT0 + 33 * 30 * kMs);
  EXPECT_LE(r.max_open_chunks(), 2u);  // memory: two chunks, whatever the bag's length
}

TEST(BagReader, SelectReturnsOnlyThoseConnections) {
  SKIP_WITHOUT_WRITER();
  test::TempDir dir;
  write_long(dir.file("long.bag"));
  BagReader r(dir.file("long.bag"));
  std::uint32_t imu = 0;
  std::uint64_t want = 0;
  for (const auto& [id, c] : r.connections()) {
    if (c.topic == "/davis_left/imu") {
      imu = id;
      want = c.messages;
    }
  }
  r.select({imu});
  BagMessage m;
  std::uint64_t n = 0;
  while (r.next(m)) {
    EXPECT_EQ(m.conn, imu);
    ++n;
  }
  EXPECT_EQ(n, want);
}

/// Bags without a usable index are read by scanning their chunks (test_bag_recovery.cpp covers
/// the cuts in detail); files that are not bags stay clear errors.
TEST(BagReader, UnclosedAndCutBagsAreScannedForeignFilesAreClearErrors) {
  SKIP_WITHOUT_WRITER();
  test::TempDir dir;
  const std::uint64_t total = write_long(dir.file("long.bag"));
  const auto bytes = slurp(dir.file("long.bag"));
  const auto count = [](const std::string& path) {
    BagReader r(path);
    BagMessage m;
    std::uint64_t n = 0;
    while (r.next(m)) ++n;
    return std::make_pair(n, r.recovery());
  };

  // A bag whose writer never closed it: index_pos = 0. Every message is there.
  auto b = bytes;
  const std::string key = "index_pos=";
  const auto at = std::search(b.begin(), b.end(), key.begin(), key.end());
  ASSERT_NE(at, b.end());
  std::fill(at + static_cast<std::ptrdiff_t>(key.size()),
            at + static_cast<std::ptrdiff_t>(key.size() + 8), 0);
  spill(dir.file("unclosed.bag"), b, b.size());
  auto [n, rec] = count(dir.file("unclosed.bag"));
  EXPECT_EQ(n, total);
  EXPECT_TRUE(rec.scanned);
  EXPECT_FALSE(rec.truncated);
  ASSERT_FALSE(rec.notes.empty());
  EXPECT_NE(rec.notes[0].find("no index"), std::string::npos) << rec.notes[0];

  // Cut inside the chunks (the index is gone): fewer messages, said to be cut.
  spill(dir.file("cut.bag"), bytes, bytes.size() / 2);
  std::tie(n, rec) = count(dir.file("cut.bag"));
  EXPECT_GT(n, total / 3);
  EXPECT_LT(n, total);
  EXPECT_TRUE(rec.truncated);
  EXPECT_TRUE(rec.scanned);
  // Cut inside the index: the chunks are whole, every message is read.
  spill(dir.file("cut_index.bag"), bytes, bytes.size() - 10);
  std::tie(n, rec) = count(dir.file("cut_index.bag"));
  EXPECT_EQ(n, total);
  EXPECT_TRUE(rec.scanned);
  ASSERT_FALSE(rec.notes.empty());
  EXPECT_NE(rec.notes[0].find("index"), std::string::npos) << rec.notes[0];

  // Cut inside the bag header record: nothing to read, an error naming the file.
  spill(dir.file("head.bag"), bytes, 100);
  EXPECT_NE(error_of(dir.file("head.bag")).find("head.bag"), std::string::npos);
  EXPECT_NE(error_of(dir.file("head.bag")).find("cut off"), std::string::npos)
      << error_of(dir.file("head.bag"));

  // Not a bag at all; no file.
  { std::ofstream(dir.file("text.bag")) << "hello, not a bag\n"; }
  EXPECT_NE(error_of(dir.file("text.bag")).find("not a ROS bag"), std::string::npos)
      << error_of(dir.file("text.bag"));
  EXPECT_NE(error_of(dir.file("absent.bag")).find("cannot open"), std::string::npos);
}

/// Random bytes flipped anywhere (header, chunks, index) and random cuts: every outcome is an
/// InputError or a stream of at most the real number of messages; nothing crashes or hangs.
/// (Most outcomes are now partial reads: only a damaged bag header is an error.)
TEST(BagReader, CorruptOrCutAnywhereIsAnErrorOrFewerMessages) {
  SKIP_WITHOUT_WRITER();
  test::TempDir dir;
  const std::uint64_t total = write_long(dir.file("bag.bag"), 1'500);  // two chunks
  const auto bytes = slurp(dir.file("bag.bag"));
  std::mt19937 rng(5);
  int errors = 0, short_reads = 0;
  for (int trial = 0; trial < 60; ++trial) {
    auto b = bytes;
    std::size_t n = b.size();
    if (trial % 3 == 2) {
      n = rng() % b.size();
    } else {
      for (int k = 0; k < 1 + trial % 4; ++k) {
        // half of the flips land in the first 5 kB (headers) or the last 5 kB (index)
        const std::size_t at = trial % 2 == 0     ? rng() % b.size()
                               : (rng() & 1) != 0 ? rng() % 5000
                                                  : b.size() - 1 - rng() % 5000;
        b[at] = static_cast<char>(b[at] ^ static_cast<char>(1 + rng() % 255));
      }
    }
    spill(dir.file("bad.bag"), b, n);
    try {
      BagReader r(dir.file("bad.bag"));
      BagMessage m;
      std::uint64_t got = 0;
      while (r.next(m)) ++got;
      EXPECT_LE(got, total) << "trial " << trial;
      if (got < total) ++short_reads;
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors + short_reads, 0);
}

}  // namespace
}  // namespace aquaev::io
