/// Corruption campaign per format (issue #15): for a ROS1 bag, MCAP (uncompressed and lz4), a
/// rosbag2 SQLite file and CDR messages, 100 seeded truncations, 100 seeded byte flips and 100
/// absurd lengths (a length field of the file overwritten with a huge or wrong value) each end in
/// a clear error (an InputError naming the input) or a partial read whose losses are counted
/// (fewer messages than written only with a report that says so); never a crash, a hang (ctest's
/// timeout) or unbounded memory (the process's peak RSS may not grow by more than 256 MB).

#include <filesystem>
#include <functional>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/cdr.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/rosbag2_reader.hpp"
#include "aquaev/io/rosbag2_writer.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

constexpr TimeNs kT0 = 1'700'000'000'000'000'000;
constexpr TimeNs kMs = 1'000'000;
namespace fs = std::filesystem;

long peak_rss_mb() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

EventArray ramp(TimeNs from, int n) {
  EventArray e;
  for (int i = 0; i < n; ++i)
    e.push_back(Event{from + i * 20'000, static_cast<std::uint16_t>(i % 90),
                      static_cast<std::uint16_t>(i % 50), (i % 3) == 0});
  return e;
}

/// What reading a (damaged) input gave.
struct Outcome {
  bool error = false;
  std::string what;
  std::uint64_t messages = 0;
  bool counted = false;  ///< the reader reported a loss, a cut or damage
};

/// Reads through open_event_source (stereo + IMU) to the end.
Outcome drain(const std::string& path) {
  Outcome o;
  try {
    SourceOptions opt;
    opt.left_topic = "/left";
    opt.right_topic = "/right";
    opt.imu_topic = "/imu";
    auto src = open_event_source(path, opt);
    o.counted = !src->info().warnings.empty();
    for (const auto& w : src->info().warnings) o.what += w + "; ";
    while (src->next()) {
    }
    const SourceStats st = src->stats();
    o.messages = st.messages;
    o.counted = o.counted || st.damaged_chunks > 0 || st.lost_messages > 0 || st.skipped_bytes > 0;
  } catch (const InputError& e) {
    o.error = true;
    o.what = e.what();
  }
  return o;
}

struct Tally {
  int errors = 0, partial = 0, full = 0;
};

/// One campaign: `make(bytes)` writes the damaged bytes where `read()` finds them.
void campaign(const std::string& name, const std::vector<char>& bytes, std::uint64_t total,
              const std::vector<std::size_t>& length_fields, std::size_t protect,
              const std::function<void(const std::vector<char>&, std::size_t)>& make,
              const std::function<Outcome()>& read, const std::string& named) {
  ASSERT_FALSE(length_fields.empty()) << name;
  std::mt19937 rng(static_cast<unsigned>(std::hash<std::string>{}(name)));
  const long rss0 = peak_rss_mb();
  Tally t[3];
  for (int kind = 0; kind < 3; ++kind) {
    for (int i = 0; i < 100; ++i) {
      auto b = bytes;
      std::size_t n = b.size();
      if (kind == 0) {  // truncation
        n = rng() % b.size();
      } else if (kind == 1) {  // 1-8 flipped bytes anywhere after the first `protect`
        for (unsigned k = 0, m = 1 + rng() % 8; k < m; ++k) {
          const std::size_t at = protect + rng() % (b.size() - protect);
          b[at] = static_cast<char>(b[at] ^ static_cast<char>(1 + rng() % 255));
        }
      } else {  // an absurd value in a length field
        static constexpr std::uint64_t kAbsurd[] = {
            0xFFFFFFFFull, 0x7FFFFFFFull, 0xFFFFFFFFFFFFFFFFull, 0x40000000ull, 0, 1};
        const std::size_t at = length_fields[rng() % length_fields.size()];
        std::uint64_t v = kAbsurd[rng() % std::size(kAbsurd)];
        if (rng() % 3 == 0) v = b.size() + rng() % 1000;
        std::memcpy(b.data() + at, &v, std::min<std::size_t>(4 + 4 * (rng() & 1), b.size() - at));
      }
      make(b, n);
      const Outcome o = read();
      const std::string what = fmt::format("{} {} #{}", name, kind, i);
      if (o.error) {
        ++t[kind].errors;
        EXPECT_NE(o.what.find(named), std::string::npos) << what << ": " << o.what;
        continue;
      }
      EXPECT_LE(o.messages, total) << what;
      if (o.messages < total) {
        ++t[kind].partial;
        EXPECT_TRUE(o.counted) << what << ": " << o.messages << " of " << total
                               << " messages and no loss reported " << o.what;
        if (!o.counted && std::getenv("AQUAEV_KEEP_FAIL"))
          std::filesystem::copy(fs::path(named).is_absolute() ? named : ".",
                                std::getenv("AQUAEV_KEEP_FAIL"));
      } else {
        ++t[kind].full;
      }
    }
  }
  const long grew = peak_rss_mb() - rss0;
  EXPECT_LT(grew, 256) << name << ": peak memory grew by " << grew << " MB";
  std::printf(
      "%-14s truncations %3d errors %3d partial %3d full | flips %3d/%3d/%3d | lengths "
      "%3d/%3d/%3d | peak RSS +%ld MB\n",
      name.c_str(), t[0].errors, t[0].partial, t[0].full, t[1].errors, t[1].partial, t[1].full,
      t[2].errors, t[2].partial, t[2].full, grew);
  EXPECT_GT(t[0].partial, 0) << name << ": no truncation gave a partial read";
}

/// 60 ms of stereo events in 4 ms messages and a 1 kHz IMU.
template <class W>
std::uint64_t write_content(W& w) {
  std::uint64_t n = 0;
  int imu = 0;
  for (int m = 0; m < 15; ++m) {
    const TimeNs stamp = kT0 + (m + 1) * 4 * kMs;
    for (; kT0 + imu * kMs <= stamp; ++imu, ++n)
      w.write_imu("/imu",
                  ImuSample{kT0 + imu * kMs, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    w.write_events("/left", stamp, ramp(kT0 + m * 4 * kMs + 1, 200), 100, 100);
    w.write_events("/right", stamp, ramp(kT0 + m * 4 * kMs + 2, 200), 100, 100);
    n += 2;
  }
  return n;
}

TEST(Corruption, Ros1Bag) {
  if (!bag_support_available()) GTEST_SKIP() << "built without rosbag support (the writer)";
  test::TempDir dir;
  std::uint64_t total = 0;
  {
    BagWriter w(dir.file("full.bag"));
    total = write_content(w);
  }
  const auto bytes = test::slurp(dir.file("full.bag"));
  ASSERT_EQ(drain(dir.file("full.bag")).messages, total);
  const auto layout = test::bag_layout(bytes);
  const std::string bad = dir.file("bad.bag");
  campaign(
      "ros1", bytes, total, layout.length_fields, 13,
      [&](const std::vector<char>& b, std::size_t n) { test::spill(bad, b, n); },
      [&] { return drain(bad); }, "bad.bag");
}

void mcap_campaign(const std::string& codec) {
  test::TempDir dir;
  std::uint64_t total = 0;
  Rosbag2WriterOptions opt;
  opt.chunk_bytes = 8 << 10;
  opt.chunk_compression = codec;
  {
    Rosbag2Writer w(dir.file("full"), opt);
    total = write_content(w);
  }
  ASSERT_EQ(drain(dir.file("full")).messages, total);
  const auto bytes = test::slurp(dir.file("full") + "/full_0.mcap");
  // Length fields of the uncompressed layout; for lz4 the walker sees the top-level records.
  auto layout = test::mcap_layout(bytes);
  // The damaged file replaces the bag's storage file (metadata.yaml stays, as on a disk error).
  fs::create_directories(dir.file("bad"));
  fs::copy_file(dir.file("full") + "/metadata.yaml", dir.file("bad") + "/metadata.yaml");
  const std::string file = dir.file("bad") + "/full_0.mcap";
  campaign(
      "mcap " + (codec.empty() ? std::string("none") : codec), bytes, total, layout.length_fields,
      8, [&](const std::vector<char>& b, std::size_t n) { test::spill(file, b, n); },
      [&] { return drain(dir.file("bad")); }, "bad");
}

TEST(Corruption, McapUncompressed) { mcap_campaign(""); }
TEST(Corruption, McapLz4) { mcap_campaign("lz4"); }

TEST(Corruption, Rosbag2Sqlite) {
  if (!rosbag2_sqlite_available()) GTEST_SKIP() << "built without libsqlite3";
  test::TempDir dir;
  std::uint64_t total = 0;
  Rosbag2WriterOptions opt;
  opt.storage = "sqlite3";
  {
    Rosbag2Writer w(dir.file("full"), opt);
    total = write_content(w);
  }
  ASSERT_EQ(drain(dir.file("full")).messages, total);
  const auto bytes = test::slurp(dir.file("full") + "/full_0.db3");
  // SQLite has no record lengths of our own: "absurd lengths" land on the header's page size
  // (16), its page count (28) and every page's cell count and content offset (4 KB pages).
  std::vector<std::size_t> fields = {16, 28};
  for (std::size_t page = 4096; page + 8 < bytes.size(); page += 4096) {
    fields.push_back(page + 3);
    fields.push_back(page + 5);
  }
  fs::create_directories(dir.file("bad"));
  fs::copy_file(dir.file("full") + "/metadata.yaml", dir.file("bad") + "/metadata.yaml");
  const std::string file = dir.file("bad") + "/full_0.db3";
  campaign(
      "sqlite", bytes, total, fields, 0,
      [&](const std::vector<char>& b, std::size_t n) { test::spill(file, b, n); },
      [&] { return drain(dir.file("bad")); }, "bad");
}

/// CDR messages: every damaged message decodes or throws InputError, and what decodes is
/// bounded by the bytes (no event from nothing).
TEST(Corruption, CdrMessages) {
  std::vector<std::vector<std::uint8_t>> msgs(4);
  cdr::serialize_event_array(msgs[0], kT0, "left", ramp(kT0, 300), 100, 100);
  cdr::serialize_imu(msgs[1], "imu", ImuSample{kT0, {1, 2, 3}, {4, 5, 6}});
  std::vector<std::uint8_t> payload(800);
  for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(i * 37);
  rosmsg::EventPacket p;
  p.header.stamp_ns = kT0;
  p.width = 640;
  p.height = 480;
  p.encoding = "libcaer";
  p.events = payload;
  cdr::serialize_event_packet(msgs[2], p);
  cdr::serialize_pose_stamped(msgs[3], "world",
                              PoseStamped{kT0, {1, 2, 3}, Eigen::Quaterniond::Identity()});
  // length fields: the frame_id string length (after the 8-byte stamp), the event count / the
  // encoding and payload lengths
  const std::vector<std::vector<std::size_t>> fields = {
      {4 + 8, msgs[0].size() - 300 * 16 + 2 - 4 - 4 - 4, msgs[0].size() - 300 * 16 + 2 - 4},
      {4 + 8},
      {4 + 8, 4 + 40, msgs[2].size() - 800 - 4},
      {4 + 8}};
  std::mt19937 rng(15);
  const long rss0 = peak_rss_mb();
  int errors = 0, decoded = 0;
  for (int i = 0; i < 300; ++i) {
    const std::size_t which = rng() % msgs.size();
    auto b = msgs[which];
    std::size_t n = b.size();
    if (i % 3 == 0) {
      n = rng() % b.size();
    } else if (i % 3 == 1) {
      for (unsigned k = 0, m = 1 + rng() % 8; k < m; ++k) b[rng() % b.size()] ^= 1 + rng() % 255;
    } else {
      const std::size_t at = fields[which][rng() % fields[which].size()];
      const std::uint32_t v =
          rng() % 2 ? 0xFFFFFFFFu : static_cast<std::uint32_t>(b.size() + rng() % 64);
      std::memcpy(b.data() + at, &v, 4);
    }
    const std::span<const std::uint8_t> m(b.data(), n);
    try {
      EventArray out;
      switch (which) {
        case 0:
          cdr::decode_event_array(m, out);
          EXPECT_LE(out.size() * 13, n);
          break;
        case 1:
          (void)cdr::decode_imu(m);
          break;
        case 2: {
          const auto q = cdr::parse_event_packet(m);
          EXPECT_LE(q.events.size(), n);
          rosmsg::PacketDecoder d;
          d.decode(q, out);  // an unknown encoding after a flip is an InputError too
          EXPECT_LE(out.size(), q.events.size() / 8);
          break;
        }
        default:
          (void)cdr::decode_pose_stamped(m);
      }
      ++decoded;
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 100);
  EXPECT_GT(decoded, 20);
  EXPECT_LT(peak_rss_mb() - rss0, 256);
  std::printf("cdr            300 damaged messages: %d InputError, %d decoded\n", errors, decoded);
}

}  // namespace
}  // namespace aquaev::io
