/// rosbag2 folders written by io::Rosbag2Writer in every storage variant (MCAP chunked none / lz4 /
/// zstd, unchunked, without summary, SQLite, per-message zstd) read back identically through
/// Rosbag2Reader and open_event_source; MCAP files cut off, without metadata.yaml, or with a
/// damaged chunk are read around with the loss counted.

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/cdr.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"
#include "aquaev/io/mcap_reader.hpp"
#include "aquaev/io/rosbag2_reader.hpp"
#include "aquaev/io/rosbag2_writer.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

constexpr TimeNs kT0 = 1'700'000'000'000'000'000;
constexpr TimeNs kMs = 1'000'000;
namespace fs = std::filesystem;

EventArray events_of(int m, int n) {
  EventArray ev;
  for (int i = 0; i < n; ++i)
    ev.push_back(Event{kT0 + m * 10 * kMs + 1 + i * (10 * kMs / n),
                       static_cast<std::uint16_t>((i * 7 + m) % 346),
                       static_cast<std::uint16_t>((i * 3) % 260), ((i + m) & 1) != 0});
  return ev;
}

/// 0.5 s of stereo dvs_msgs events (10 ms messages of 500 events) and a 1 kHz IMU, in time
/// order (topic_after_topic: all events first, then all IMU samples). Returns the message count.
std::uint64_t write_bag(const std::string& folder, Rosbag2WriterOptions opt,
                        bool topic_after_topic = false) {
  Rosbag2Writer w(folder, opt);
  std::uint64_t n = 0;
  const auto imu = [&](int i) {
    w.write_imu("/imu", ImuSample{kT0 + i * kMs, {0.1 * i, 0, 9.81}, {0, 0, 0.01 * i}});
    ++n;
  };
  int k = 0;
  for (int m = 0; m < 50; ++m) {
    const TimeNs stamp = kT0 + (m + 1) * 10 * kMs;
    if (!topic_after_topic) {
      for (; kT0 + k * kMs <= stamp; ++k) imu(k);
    }
    w.write_events("/left/events", stamp, events_of(m, 500), 346, 260);
    w.write_events("/right/events", stamp, events_of(m + 1000, 500), 346, 260);
    n += 2;
  }
  if (topic_after_topic) {
    for (; k <= 500; ++k) imu(k);
  }
  w.close();
  return n;
}

struct Msg {
  std::string topic;
  TimeNs t;
  std::vector<std::uint8_t> data;
  bool operator==(const Msg&) const = default;
};

std::vector<Msg> read_all(const std::string& path, RecoveryReport* rec = nullptr) {
  Rosbag2Reader r(path);
  std::vector<Msg> out;
  Rosbag2Message m;
  while (r.next(m)) {
    out.push_back({r.topics()[m.topic].name, m.t_ns, {m.data.begin(), m.data.end()}});
  }
  if (rec != nullptr) *rec = r.recovery();
  return out;
}

SourceOptions stereo() {
  SourceOptions o;
  o.left_topic = "/left/events";
  o.right_topic = "/right/events";
  o.imu_topic = "/imu";
  return o;
}

std::vector<StereoEventPacket> packets_of(const std::string& path) {
  auto src = open_event_source(path, stereo());
  std::vector<StereoEventPacket> out;
  while (auto p = src->next()) out.push_back(std::move(*p));
  return out;
}

std::vector<Rosbag2WriterOptions> variants() {
  std::vector<Rosbag2WriterOptions> v;
  Rosbag2WriterOptions o;
  o.chunk_bytes = 64 << 10;
  v.push_back(o);  // chunked, uncompressed
  o.chunk_compression = "lz4";
  v.push_back(o);
  o.chunk_compression = "zstd";
  v.push_back(o);
  o.chunk_compression = "";
  o.summary = false;
  v.push_back(o);  // no summary: found by a scan
  o.summary = true;
  o.chunk_bytes = 0;
  v.push_back(o);  // messages outside chunks
  o.chunk_bytes = 64 << 10;
  o.message_compression = "zstd";
  v.push_back(o);  // rosbag2 compression_mode MESSAGE
  o.message_compression = "";
  if (rosbag2_sqlite_available()) {
    o.storage = "sqlite3";
    v.push_back(o);
  }
  return v;
}

std::string name_of(const Rosbag2WriterOptions& o) {
  return fmt::format("{}{}{}{}{}", o.storage, o.chunk_bytes == 0 ? " unchunked" : "",
                     o.chunk_compression.empty() ? "" : " " + o.chunk_compression,
                     o.summary ? "" : " no-summary",
                     o.message_compression.empty() ? "" : " msg-" + o.message_compression);
}

TEST(Rosbag2, EveryStorageVariantReadsBackIdentically) {
  test::TempDir dir;
  Rosbag2WriterOptions plain;
  plain.chunk_bytes = 64 << 10;
  const std::uint64_t total = write_bag(dir.file("ref"), plain);
  const auto ref = read_all(dir.file("ref"));
  ASSERT_EQ(ref.size(), total);
  ASSERT_TRUE(
      std::is_sorted(ref.begin(), ref.end(), [](const Msg& a, const Msg& b) { return a.t < b.t; }));
  const auto ref_packets = packets_of(dir.file("ref"));
  ASSERT_GT(ref_packets.size(), 20u);
  std::uint64_t events = 0;
  for (const auto& p : ref_packets) events += p.left.size() + p.right.size();
  EXPECT_EQ(events, 50u * 2 * 500);
  int i = 0;
  for (const auto& opt : variants()) {
    const std::string bag = dir.file(fmt::format("v{}", i++));
    write_bag(bag, opt);
    RecoveryReport rec;
    const auto got = read_all(bag, &rec);
    const std::string what = name_of(opt);
    ASSERT_EQ(got.size(), ref.size()) << what;
    for (std::size_t k = 0; k < ref.size(); ++k) EXPECT_EQ(got[k], ref[k]) << what << " " << k;
    EXPECT_TRUE(rec.clean()) << what;
    EXPECT_EQ(rec.scanned, opt.storage == "mcap" && (!opt.summary || opt.chunk_bytes == 0)) << what;
    const auto packets = packets_of(bag);
    ASSERT_EQ(packets.size(), ref_packets.size()) << what;
    for (std::size_t k = 0; k < packets.size(); ++k)
      EXPECT_TRUE(packets[k] == ref_packets[k]) << what << " packet " << k;
    const InputSummary s = inspect_input(bag);
    EXPECT_EQ(s.format, "rosbag2");
    EXPECT_EQ(s.storage, opt.storage);
    EXPECT_EQ(s.messages, total) << what;
    EXPECT_EQ(s.topics.size(), 3u);
  }
}

/// Chunks that overlap in time (a writer that wrote topic after topic) are merged in time order.
TEST(Rosbag2, OverlappingMcapChunksComeOutInTimeOrder) {
  test::TempDir dir;
  Rosbag2WriterOptions o;
  o.chunk_bytes = 16 << 10;
  const std::uint64_t total = write_bag(dir.file("tat"), o, /*topic_after_topic=*/true);
  McapReader r(dir.file("tat") + "/tat_0.mcap");
  EXPECT_GT(r.chunk_count(), 20u);
  McapMessage m;
  TimeNs last = 0;
  std::uint64_t n = 0;
  while (r.next(m)) {
    EXPECT_GE(m.log_time_ns, last);
    last = m.log_time_ns;
    ++n;
  }
  EXPECT_EQ(n, total);
  EXPECT_GT(r.max_open_chunks(), 2u);
  EXPECT_TRUE(r.recovery().clean());
}

TEST(Rosbag2, CutMcapReadsEveryWholeMessageBeforeTheCut) {
  test::TempDir dir;
  Rosbag2WriterOptions o;
  o.chunk_bytes = 32 << 10;
  const std::uint64_t total = write_bag(dir.file("full"), o);
  const std::string file = dir.file("full") + "/full_0.mcap";
  const auto bytes = test::slurp(file);
  const auto ends = test::mcap_layout(bytes).message_ends;
  ASSERT_EQ(ends.size(), total);
  std::mt19937 rng(8);
  fs::create_directories(dir.file("cut"));
  for (int i = 0; i < 120; ++i) {
    const std::size_t cut = i == 0 ? bytes.size() - 1 : 100 + rng() % (bytes.size() - 100);
    // A recording cut off has no metadata.yaml: the folder holds the storage file alone.
    test::spill(dir.file("cut") + "/cut_0.mcap", bytes, cut);
    RecoveryReport rec;
    const auto got = read_all(dir.file("cut"), &rec);
    const auto want =
        static_cast<std::size_t>(std::upper_bound(ends.begin(), ends.end(), cut) - ends.begin());
    EXPECT_EQ(got.size(), want) << "cut at " << cut;
    EXPECT_TRUE(rec.scanned);
    EXPECT_FALSE(rec.clean());
    ASSERT_FALSE(rec.notes.empty());
    EXPECT_NE(rec.notes[0].find("no metadata.yaml"), std::string::npos) << rec.notes[0];
  }
}

TEST(Rosbag2, CutCompressedMcapReadsWholeChunksAndTheCutChunksBlocks) {
  test::TempDir dir;
  for (const char* codec : {"lz4", "zstd"}) {
    Rosbag2WriterOptions o;
    o.chunk_bytes = 32 << 10;
    o.chunk_compression = codec;
    const std::string bag = dir.file(codec);
    const std::uint64_t total = write_bag(bag, o);
    const auto bytes = test::slurp(bag + "/" + codec + "_0.mcap");
    std::vector<std::size_t> cuts;
    std::mt19937 rng(3);
    for (int i = 0; i < 40; ++i) cuts.push_back(100 + rng() % (bytes.size() - 100));
    std::sort(cuts.begin(), cuts.end());
    std::size_t last = 0;
    const std::string cut_dir = dir.file(std::string("cut_") + codec);
    fs::create_directories(cut_dir);
    for (std::size_t cut : cuts) {
      test::spill(cut_dir + "/c_0.mcap", bytes, cut);
      RecoveryReport rec;
      const auto got = read_all(cut_dir, &rec);
      EXPECT_GE(got.size(), last) << codec << " cut at " << cut;  // more file, never fewer
      EXPECT_LT(got.size(), total) << codec << " cut at " << cut;
      EXPECT_TRUE(rec.truncated) << codec << " cut at " << cut;
      last = got.size();
    }
    EXPECT_GT(last, total / 2) << codec;
  }
}

/// A chunk in the middle with damaged bytes: its CRC fails, it is skipped and counted; the rest
/// is read (with the summary, and by a scan when the footer is gone).
TEST(Rosbag2, DamagedMcapChunkIsSkippedByCrc) {
  test::TempDir dir;
  Rosbag2WriterOptions o;
  o.chunk_bytes = 32 << 10;
  const std::uint64_t total = write_bag(dir.file("full"), o);
  const auto bytes = test::slurp(dir.file("full") + "/full_0.mcap");
  const auto ends = test::mcap_layout(bytes).message_ends;
  for (bool with_summary : {true, false}) {
    auto b = bytes;
    const std::size_t hit = ends[ends.size() / 2] - 100;  // inside a message's event data
    b[hit] = static_cast<char>(b[hit] ^ 0x5A);
    const std::string d = dir.file(with_summary ? "damaged" : "damaged_cut");
    fs::create_directories(d);
    std::size_t n = b.size();
    if (!with_summary) n -= 200;  // footer and summary gone
    test::spill(d + "/x_0.mcap", b, n);
    RecoveryReport rec;
    const auto got = read_all(d, &rec);
    EXPECT_EQ(rec.damaged_chunks, 1u) << with_summary;
    EXPECT_LT(got.size(), total);
    EXPECT_GT(got.size(), total / 2);
    bool crc_note = false;
    for (const auto& note : rec.notes) crc_note = crc_note || note.find("CRC") != std::string::npos;
    EXPECT_TRUE(crc_note);
    auto src = open_event_source(d, stereo());
    std::uint64_t events = 0;
    while (auto p = src->next()) events += p->left.size() + p->right.size();
    EXPECT_GT(events, 0u);
    EXPECT_EQ(src->stats().damaged_chunks, 1u);
  }
}

TEST(Rosbag2, MissingTopicsTypesAndFoldersAreClearErrors) {
  test::TempDir dir;
  Rosbag2WriterOptions o;
  write_bag(dir.file("bag"), o);
  SourceOptions opt;  // default /davis_left/events is not in this bag
  try {
    open_event_source(dir.file("bag"), opt);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("/davis_left/events"), std::string::npos) << m;
    EXPECT_NE(m.find("/left/events (dvs_msgs/msg/EventArray)"), std::string::npos) << m;
  }
  opt.left_topic = "/imu";
  EXPECT_THROW(open_event_source(dir.file("bag"), opt), InputError);
  fs::create_directories(dir.file("empty"));
  EXPECT_THROW(open_event_source(dir.file("empty"), SourceOptions{}), InputError);
  // Whole-file compression is named with the way out.
  fs::create_directories(dir.file("filemode"));
  {
    std::ofstream m(dir.file("filemode") + "/metadata.yaml");
    m << "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  compression_format: zstd\n"
         "  compression_mode: FILE\n  relative_file_paths:\n    - filemode_0.mcap.zstd\n";
  }
  test::spill(dir.file("filemode") + "/filemode_0.mcap.zstd", std::vector<char>(10, 'x'), 10);
  try {
    inspect_input(dir.file("filemode"));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("zstd -d"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aquaev::io
