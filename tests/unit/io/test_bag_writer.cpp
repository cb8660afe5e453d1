/// io::BagWriter against python3-rosbag: python reads our bag message by message (deserialising
/// with classes generated from our connection headers) and writes its own bag from the same
/// content; both bags read back through open_event_source to identical packets.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "aquaev/io/bag_reader.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"
#include "aquaev/io/ros_messages.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

struct Content {
  struct Arr {
    std::string topic;
    TimeNs stamp;
    int w, h;
    EventArray ev;
  };
  std::vector<Arr> arrays;
  std::vector<std::pair<std::string, ImuSample>> imu;
  std::vector<std::tuple<std::string, PoseStamped, std::string>> poses;
};

/// Stereo events at 100 Hz messages, IMU at 1 kHz, poses at 100 Hz, 0.3 s.
Content make_content() {
  std::mt19937 rng(7);
  Content c;
  const TimeNs t0 = 1'600'000'000'123'456'789;
  for (int k = 0; k < 30; ++k) {
    for (const char* topic : {"/davis_left/events", "/davis_right/events"}) {
      Content::Arr a{topic, t0 + (k + 1) * 10'000'000, 346, 260, {}};
      const int n = 50 + static_cast<int>(rng() % 400);
      TimeNs t = t0 + k * 10'000'000;
      for (int i = 0; i < n; ++i) {
        t += 1 + static_cast<TimeNs>(rng() % (10'000'000 / n));
        a.ev.push_back(Event{t, static_cast<std::uint16_t>(rng() % 346),
                             static_cast<std::uint16_t>(rng() % 260), (rng() & 1) != 0});
      }
      c.arrays.push_back(a);
    }
  }
  std::normal_distribution<double> nd;
  for (int k = 0; k < 300; ++k) {
    ImuSample s;
    s.t_ns = t0 + k * 1'000'000 + 17;
    s.acc = Eigen::Vector3d(nd(rng), nd(rng), 9.81 + nd(rng));
    s.gyro = Eigen::Vector3d(nd(rng), nd(rng), nd(rng)) * 0.1;
    c.imu.emplace_back("/davis_left/imu", s);
  }
  for (int k = 0; k < 30; ++k) {
    PoseStamped p;
    p.t_ns = t0 + k * 10'000'000 + 5;
    p.p_w_b = Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    p.q_w_b = Eigen::Quaterniond(Eigen::Vector4d(nd(rng), nd(rng), nd(rng), nd(rng)).normalized());
    c.poses.emplace_back("/gt/pose", p, "world");
  }
  return c;
}

std::string spec_text(const Content& c) {
  std::string s;
  for (const auto& a : c.arrays) {
    s += fmt::format("E {} {} {} {} {}\n", a.topic, a.stamp, a.w, a.h, a.ev.size());
    for (const Event& e : a.ev)
      s += fmt::format("{} {} {} {}\n", e.t_ns, e.x, e.y, e.polarity ? 1 : 0);
  }
  for (const auto& [topic, i] : c.imu) {
    s += fmt::format("I {} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", topic, i.t_ns,
                     i.acc.x(), i.acc.y(), i.acc.z(), i.gyro.x(), i.gyro.y(), i.gyro.z());
  }
  for (const auto& [topic, p, frame] : c.poses) {
    s += fmt::format("P {} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {}\n", topic,
                     p.t_ns, p.p_w_b.x(), p.p_w_b.y(), p.p_w_b.z(), p.q_w_b.x(), p.q_w_b.y(),
                     p.q_w_b.z(), p.q_w_b.w(), frame);
  }
  return s;
}

/// Parses the spec format back into Content keyed for order-free comparison.
Content parse_spec(const std::string& path) {
  std::ifstream in(path);
  Content c;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string kind, topic;
    ls >> kind >> topic;
    if (kind == "E") {
      Content::Arr a{topic, 0, 0, 0, {}};
      std::size_t n = 0;
      ls >> a.stamp >> a.w >> a.h >> n;
      for (std::size_t i = 0; i < n && std::getline(in, line); ++i) {
        std::istringstream es(line);
        Event e;
        int x = 0, y = 0, p = 0;
        es >> e.t_ns >> x >> y >> p;
        e.x = static_cast<std::uint16_t>(x);
        e.y = static_cast<std::uint16_t>(y);
        e.polarity = p != 0;
        a.ev.push_back(e);
      }
      c.arrays.push_back(a);
    } else if (kind == "I") {
      ImuSample s;
      std::string v[6];
      ls >> s.t_ns >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5];
      for (int i = 0; i < 3; ++i) s.acc[i] = std::stod(v[i]);
      for (int i = 0; i < 3; ++i) s.gyro[i] = std::stod(v[3 + i]);
      c.imu.emplace_back(topic, s);
    } else if (kind == "P") {
      PoseStamped p;
      std::string v[7], frame;
      ls >> p.t_ns >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6] >> frame;
      p.p_w_b = Eigen::Vector3d(std::stod(v[0]), std::stod(v[1]), std::stod(v[2]));
      p.q_w_b =
          Eigen::Quaterniond(std::stod(v[6]), std::stod(v[3]), std::stod(v[4]), std::stod(v[5]));
      c.poses.emplace_back(topic, p, frame);
    }
  }
  return c;
}

void write_ours(const Content& c, const std::string& path) {
  BagWriter w(path);
  // Interleave roughly in time, as a recorder would.
  std::size_t ia = 0, ii = 0, ip = 0;
  while (ia < c.arrays.size() || ii < c.imu.size() || ip < c.poses.size()) {
    const TimeNs ta = ia < c.arrays.size() ? c.arrays[ia].stamp : INT64_MAX;
    const TimeNs ti = ii < c.imu.size() ? c.imu[ii].second.t_ns : INT64_MAX;
    const TimeNs tp = ip < c.poses.size() ? std::get<1>(c.poses[ip]).t_ns : INT64_MAX;
    if (ta <= ti && ta <= tp) {
      const auto& a = c.arrays[ia++];
      w.write_events(a.topic, a.stamp, a.ev, a.w, a.h);
    } else if (ti <= tp) {
      w.write_imu(c.imu[ii].first, c.imu[ii].second);
      ++ii;
    } else {
      w.write_pose(std::get<0>(c.poses[ip]), std::get<1>(c.poses[ip]), std::get<2>(c.poses[ip]));
      ++ip;
    }
  }
  w.close();
}

std::vector<StereoEventPacket> read_all(const std::string& path, SourceStats* stats = nullptr) {
  SourceOptions opt;
  opt.gt_topic = "/gt/pose";
  auto src = open_event_source(path, opt);
  EXPECT_TRUE(src->info().has_right);
  EXPECT_TRUE(src->info().has_imu);
  EXPECT_TRUE(src->info().has_ground_truth);
  EXPECT_EQ(src->info().width, 346);
  EXPECT_EQ(src->info().height, 260);
  std::vector<StereoEventPacket> out;
  while (auto p = src->next()) out.push_back(std::move(*p));
  if (stats != nullptr) *stats = src->stats();
  return out;
}

int run(const std::string& cmd, std::string* output = nullptr) {
  std::FILE* f = ::popen((cmd + " 2>&1").c_str(), "r");
  if (f == nullptr) return -1;
  char buf[4096];
  std::string out;
  while (std::fgets(buf, sizeof buf, f) != nullptr) out += buf;
  const int status = ::pclose(f);
  if (output != nullptr) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

#define SKIP_WITHOUT_ROSBAG() \
  if (!bag_support_available()) GTEST_SKIP() << "built without rosbag support"

/// Skips unless /usr/bin/python3 exists and imports `modules` (a string literal).
#define SKIP_WITHOUT_PYTHON(modules)                                                           \
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "/usr/bin/python3 absent"; \
  if (std::string why; run("/usr/bin/python3 -c 'import " modules "'", &why) != 0)             \
  GTEST_SKIP() << "/usr/bin/python3 cannot import " modules ": " << why

/// The test content in a fresh folder, as spec.txt (for python) and as our bag ours.bag.
struct Written {
  test::TempDir dir;
  Content c = make_content();
  Written() {
    std::ofstream(dir.file("spec.txt")) << spec_text(c);
    write_ours(c, dir.file("ours.bag"));
  }
};

const std::string kRoundtripScript =
    std::string(AQUAEV_SOURCE_DIR) + "/tests/scripts/rosbag_roundtrip.py";

TEST(BagWriter, ReadsBackEveryMessage) {
  SKIP_WITHOUT_ROSBAG();
  test::TempDir dir;
  const Content c = make_content();
  write_ours(c, dir.file("ours.bag"));
  SourceStats st;
  const auto packets = read_all(dir.file("ours.bag"), &st);
  std::size_t left = 0, right = 0, imu = 0, gt = 0;
  for (const auto& p : packets) {
    left += p.left.size();
    right += p.right.size();
    imu += p.imu.size();
    gt += p.ground_truth.size();
  }
  std::size_t want_left = 0, want_right = 0;
  for (const auto& a : c.arrays)
    (a.topic == "/davis_left/events" ? want_left : want_right) += a.ev.size();
  EXPECT_EQ(left, want_left);
  EXPECT_EQ(right, want_right);
  EXPECT_EQ(gt, c.poses.size());
  EXPECT_GT(imu, c.imu.size() - 20);  // the samples after the last event are not packed
  EXPECT_EQ(st.dropped_late_events, 0u);
  EXPECT_EQ(st.resorted_events, 0u);
  // The first left event and first IMU sample come back bit-exact.
  EXPECT_EQ(packets.front().left.front(), c.arrays[0].ev.front());
  EXPECT_EQ(packets.front().imu.front(), c.imu[0].second);
  EXPECT_EQ(packets.front().ground_truth.front(), std::get<1>(c.poses[0]));
}

TEST(BagWriter, InspectSeesTopicsAndCounts) {
  SKIP_WITHOUT_ROSBAG();
  test::TempDir dir;
  const Content c = make_content();
  write_ours(c, dir.file("ours.bag"));
  const InputSummary s = inspect_input(dir.file("ours.bag"));
  std::map<std::string, TopicSummary> by;
  for (const auto& t : s.topics) by[t.name] = t;
  ASSERT_EQ(by.size(), 4u);
  EXPECT_EQ(by["/davis_left/events"].type, "dvs_msgs/EventArray");
  EXPECT_EQ(by["/davis_left/events"].md5, "5e8beee5a6c107e504c2e78903c224b8");
  EXPECT_EQ(by["/davis_left/events"].messages, 30u);
  EXPECT_EQ(by["/davis_left/imu"].type, "sensor_msgs/Imu");
  EXPECT_EQ(by["/davis_left/imu"].messages, 300u);
  EXPECT_EQ(by["/gt/pose"].type, "geometry_msgs/PoseStamped");
  std::uint64_t on = 0, off = 0;
  for (const auto& a : c.arrays) {
    if (a.topic != "/davis_right/events") continue;
    for (const Event& e : a.ev) ++(e.polarity ? on : off);
  }
  EXPECT_EQ(by["/davis_right/events"].on, on);
  EXPECT_EQ(by["/davis_right/events"].off, off);
}

TEST(BagWriter, CannotCreateIsInputError) {
  SKIP_WITHOUT_ROSBAG();
  EXPECT_THROW(BagWriter("/nonexistent_dir_aquaev/x.bag"), InputError);
}

TEST(BagWriter, PythonRosbagReadsOursAndWritesIdentical) {
  SKIP_WITHOUT_ROSBAG();
  SKIP_WITHOUT_PYTHON("rosbag, genpy");
  const Written w;
  const auto& [dir, c] = w;
  std::string out;
  const int rc =
      run(fmt::format("/usr/bin/python3 {} {} {} {} {}", kRoundtripScript, dir.file("spec.txt"),
                      dir.file("ours.bag"), dir.file("theirs.bag"), dir.file("dump.txt")),
          &out);
  ASSERT_EQ(rc, 0) << out;
  // genmsg's md5 of each definition equals the one our writer stamps.
  EXPECT_NE(out.find(fmt::format("dvs_msgs/EventArray {}", rosmsg::dvs_event_array_type().md5)),
            std::string::npos)
      << out;
  EXPECT_NE(out.find(fmt::format("sensor_msgs/Imu {}", rosmsg::imu_type().md5)), std::string::npos);
  EXPECT_NE(out.find(fmt::format("geometry_msgs/PoseStamped {}", rosmsg::pose_stamped_type().md5)),
            std::string::npos);

  // (1) python3-rosbag read every message of our bag exactly (python dumps in bag-time order;
  // compare per kind in order).
  const Content got = parse_spec(dir.file("dump.txt"));
  ASSERT_EQ(got.arrays.size(), c.arrays.size());
  for (std::size_t i = 0; i < c.arrays.size(); ++i) {
    EXPECT_EQ(got.arrays[i].topic, c.arrays[i].topic);
    EXPECT_EQ(got.arrays[i].stamp, c.arrays[i].stamp);
    EXPECT_EQ(got.arrays[i].w, c.arrays[i].w);
    EXPECT_EQ(got.arrays[i].h, c.arrays[i].h);
    EXPECT_EQ(got.arrays[i].ev, c.arrays[i].ev) << "array " << i;
  }
  ASSERT_EQ(got.imu.size(), c.imu.size());
  for (std::size_t i = 0; i < c.imu.size(); ++i) EXPECT_EQ(got.imu[i], c.imu[i]) << "imu " << i;
  ASSERT_EQ(got.poses.size(), c.poses.size());
  for (std::size_t i = 0; i < c.poses.size(); ++i)
    EXPECT_EQ(got.poses[i], c.poses[i]) << "pose " << i;

  // (2) The bag python wrote and ours read back to identical packets.
  const auto ours = read_all(dir.file("ours.bag"));
  const auto theirs = read_all(dir.file("theirs.bag"));
  ASSERT_EQ(ours.size(), theirs.size());
  ASSERT_GT(ours.size(), 10u);
  for (std::size_t i = 0; i < ours.size(); ++i) EXPECT_TRUE(ours[i] == theirs[i]) << "packet " << i;

  // (3) Debian's `rosbag info` reads our bag.
  if (std::filesystem::exists("/usr/bin/rosbag")) {
    ASSERT_EQ(run("/usr/bin/rosbag info " + dir.file("ours.bag"), &out), 0) << out;
    EXPECT_NE(out.find("dvs_msgs/EventArray"), std::string::npos) << out;
    EXPECT_NE(out.find("/davis_left/imu"), std::string::npos) << out;
    EXPECT_NE(out.find("messages:    390"), std::string::npos) << out;
  }
}

/// python3-rosbag writes the content topic after topic (every event message, then every IMU
/// sample, then the poses) in 4 kB chunks, uncompressed, bz2 and lz4: the chunks overlap in
/// time, so the reader must merge them; every variant reads back to the packets of our bag.
TEST(BagWriter, PythonCompressedTopicAfterTopicBagsReadIdentically) {
  SKIP_WITHOUT_ROSBAG();
  SKIP_WITHOUT_PYTHON("rosbag, genpy, roslz4");
  const Written w;
  const auto& dir = w.dir;
  std::string out;
  const auto ours = read_all(dir.file("ours.bag"));
  ASSERT_GT(ours.size(), 10u);
  for (const char* compression : {"none", "bz2", "lz4"}) {
    const std::string bag = dir.file(fmt::format("{}.bag", compression));
    ASSERT_EQ(run(fmt::format("/usr/bin/python3 {} --write {} {} {} 4096", kRoundtripScript,
                              dir.file("spec.txt"), bag, compression),
                  &out),
              0)
        << out;
    BagReader reader(bag);
    EXPECT_GT(reader.chunk_count(), 20u) << compression;
    std::uint64_t n = 0, listed = 0;
    TimeNs last = 0;
    BagMessage m;
    while (reader.next(m)) {
      EXPECT_GE(m.t_ns, last) << compression << " message " << n;
      last = m.t_ns;
      ++n;
    }
    for (const auto& [id, conn] : reader.connections()) listed += conn.messages;
    EXPECT_EQ(n, 390u) << compression;
    EXPECT_EQ(listed, 390u) << compression;
    EXPECT_GT(reader.max_open_chunks(), 2u) << compression << ": chunks should overlap";
    const auto theirs = read_all(bag);
    ASSERT_EQ(theirs.size(), ours.size()) << compression;
    for (std::size_t i = 0; i < ours.size(); ++i)
      EXPECT_TRUE(ours[i] == theirs[i]) << compression << " packet " << i;
    // Flipped bytes inside compressed chunks: an InputError or fewer messages, never a crash.
    const auto bytes = test::slurp(bag);
    std::mt19937 rng(9);
    for (int trial = 0; trial < 10; ++trial) {
      auto b = bytes;
      for (int k = 0; k < 3; ++k) {
        const std::size_t at = 4200 + rng() % (b.size() / 2);
        b[at] = static_cast<char>(b[at] ^ static_cast<char>(1 + rng() % 255));
      }
      test::spill(dir.file("bad.bag"), b, b.size());
      try {
        BagReader bad(dir.file("bad.bag"));
        std::uint64_t k = 0;
        while (bad.next(m)) ++k;
        EXPECT_LE(k, 390u) << compression;
      } catch (const InputError&) {
      }
    }
  }
}

}  // namespace
}  // namespace aquaev::io
