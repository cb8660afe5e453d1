/// Writes the seed corpora of the fuzz targets (fuzz/corpus/<target>/, kept in the tree, where
/// <target> is the target's name without "fuzz_"):
///   fuzz_make_seeds OUT_DIR
/// Small recordings written by our own writers (ROS1 bag, MCAP in every variant), serialised
/// messages with the selector byte of fuzz_cdr / fuzz_ros_decoders, and synthetic inputs of
/// fuzz_evt, fuzz_aedat4 and fuzz_ecd made with the test encoders and writer of tests/unit/io.
/// No real data: the files in ../shared/data stay outside the tree.

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/cdr.hpp"
#include "aquaev/io/ros_messages.hpp"
#include "aquaev/io/rosbag2_writer.hpp"

#include "../src/io/decompress.hpp"
#include "aedat4_writer.hpp"
#include "evt_encode.hpp"

namespace fs = std::filesystem;
using namespace aquaev;
using namespace aquaev::io;

namespace {

constexpr TimeNs kT0 = 1'700'000'000'000'000'000;
int written = 0;

std::vector<std::uint8_t> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void seed(const fs::path& dir, const std::string& name, const std::vector<std::uint8_t>& b) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  ++written;
}

std::vector<std::uint8_t> with_prefix(std::vector<std::uint8_t> prefix,
                                      const std::vector<std::uint8_t>& body) {
  prefix.insert(prefix.end(), body.begin(), body.end());
  return prefix;
}

std::vector<std::uint8_t> text(const std::string& s) { return {s.begin(), s.end()}; }

EventArray ramp(TimeNs from, int n) {
  EventArray e;
  for (int i = 0; i < n; ++i)
    e.push_back(Event{from + i * 50'000, static_cast<std::uint16_t>(i % 40),
                      static_cast<std::uint16_t>(i % 30), (i % 3) == 0});
  return e;
}

template <class W>
void content(W& w) {
  for (int m = 0; m < 4; ++m) {
    const TimeNs stamp = kT0 + (m + 1) * 2'000'000;
    w.write_imu("/imu", ImuSample{stamp - 1'000'000, {0.1, 0.2, 9.8}, {0.01, 0, 0}});
    w.write_events("/left", stamp, ramp(kT0 + m * 2'000'000 + 1, 12), 40, 30);
    w.write_events("/right", stamp, ramp(kT0 + m * 2'000'000 + 2, 12), 40, 30);
  }
  w.write_pose("/gt", PoseStamped{kT0 + 1'000'000, {1, 2, 3}, Eigen::Quaterniond::Identity()});
}

/// Payloads of the four EventPacket encodings.
std::vector<std::pair<std::string, std::vector<std::uint8_t>>> payloads() {
  const auto words = [](std::initializer_list<std::uint16_t> w) {
    std::vector<std::uint8_t> b(w.size() * 2);
    std::memcpy(b.data(), std::data(w), b.size());
    return b;
  };
  std::vector<std::uint8_t> mono(16), caer(16);
  const std::uint64_t m0 = (1ull << 63) | (3ull << 48) | (5ull << 32) | 1000, m1 = (7ull << 32) | 9;
  std::memcpy(mono.data(), &m0, 8);
  std::memcpy(mono.data() + 8, &m1, 8);
  const std::uint32_t c[4] = {(5u << 17) | (3u << 2) | 2u, 10u, (6u << 17) | (4u << 2),
                              0x7FFFFFF0u};
  std::memcpy(caer.data(), c, 16);
  return {{"evt3", words({0x8001, 0x6002, 0x0003, 0x2004, 0x3810, 0x4FFF, 0x5F0F, 0xA001, 0x8000})},
          {"mono", mono},
          {"libcaer", caer},
          {"libcaer_cmp", words({0x0001, 0x1002, 0x2005, 0x3803, 0x4810, 0x50FF})}};
}

/// ROS1 bags: closed, unindexed (index_pos 0, no index), cut inside its chunk.
void bag_seeds(const fs::path& out, const fs::path& tmp) {
  if (!bag_support_available()) return;
  {
    BagWriter w((tmp / "a.bag").string());
    content(w);
  }
  auto b = slurp(tmp / "a.bag");
  seed(out, "closed.bag", b);
  const std::string key = "index_pos=";
  auto at = std::search(b.begin(), b.end(), key.begin(), key.end());
  std::uint64_t index_pos = 0;
  std::memcpy(&index_pos, &*(at + 10), 8);
  std::fill(at + 10, at + 18, 0);
  const auto end = b.begin() + static_cast<std::ptrdiff_t>(index_pos);
  seed(out, "unindexed.bag", {b.begin(), end});
  seed(out, "cut.bag", {b.begin(), end - 300});
}

/// MCAP: chunked (none, lz4, zstd), unchunked, without summary, per-message zstd, cut.
void mcap_seeds(const fs::path& out, const fs::path& tmp) {
  struct Variant {
    const char* name;
    std::string compression;
    std::uint64_t chunk;
    bool summary;
    std::string message;
  };
  const Variant variants[] = {
      {"chunked", "", 2048, true, ""},    {"lz4", "lz4", 2048, true, ""},
      {"zstd", "zstd", 2048, true, ""},   {"unchunked", "", 0, true, ""},
      {"nosummary", "", 2048, false, ""}, {"msgzstd", "", 4096, true, "zstd"}};
  for (const auto& v : variants) {
    Rosbag2WriterOptions o;
    o.chunk_compression = v.compression;
    o.chunk_bytes = v.chunk;
    o.summary = v.summary;
    o.message_compression = v.message;
    const fs::path dir = tmp / v.name;
    std::string file;
    {
      Rosbag2Writer w(dir.string(), o);
      content(w);
      w.close();
      file = w.file();
    }
    const auto b = slurp(file);
    seed(out, std::string(v.name) + ".mcap", b);
    if (std::string(v.name) == "chunked")
      seed(out, "cut.mcap", {b.begin(), b.begin() + static_cast<std::ptrdiff_t>(b.size() * 2 / 3)});
  }
}

/// CDR messages (fuzz_cdr selectors) and ROS1 messages (fuzz_ros_decoders selectors).
void message_seeds(const fs::path& cdr_dir, const fs::path& ros_dir) {
  std::vector<std::uint8_t> m;
  cdr::serialize_event_array(m, kT0, "left", ramp(kT0, 20), 40, 30);
  seed(cdr_dir, "event_array", with_prefix({0}, m));
  int k = 0;
  for (const auto& [enc, payload] : payloads()) {
    rosmsg::EventPacket p;
    p.header.stamp_ns = kT0;
    p.width = 640;
    p.height = 480;
    p.time_base = static_cast<std::uint64_t>(kT0);
    p.encoding = enc;
    p.events = payload;
    cdr::serialize_event_packet(m, p);
    seed(cdr_dir, "packet_" + enc, with_prefix({1}, m));
    std::vector<std::uint8_t> z;
    detail::compress("zstd", m, z);
    seed(cdr_dir, "zstd_packet_" + enc, with_prefix({6}, z));
    rosmsg::serialize_event_packet(m, p);
    seed(ros_dir, "packet_" + enc, with_prefix({1}, m));
    seed(ros_dir, "payload_" + enc, with_prefix({static_cast<std::uint8_t>(4 + k++)}, payload));
  }
  cdr::serialize_imu(m, "imu", ImuSample{kT0, {1, 2, 3}, {4, 5, 6}});
  seed(cdr_dir, "imu", with_prefix({2}, m));
  cdr::serialize_pose_stamped(m, "world",
                              PoseStamped{kT0, {1, 2, 3}, Eigen::Quaterniond::Identity()});
  seed(cdr_dir, "pose", with_prefix({3}, m));
  rosmsg::serialize_event_array(m, 1, kT0, "left", ramp(kT0, 20), 40, 30);
  seed(ros_dir, "event_array", with_prefix({0}, m));
  rosmsg::serialize_imu(m, 1, "imu", ImuSample{kT0, {1, 2, 3}, {4, 5, 6}});
  seed(ros_dir, "imu", with_prefix({2}, m));
  rosmsg::serialize_pose_stamped(m, 1, "world",
                                 PoseStamped{kT0, {1, 2, 3}, Eigen::Quaterniond::Identity()});
  seed(ros_dir, "pose", with_prefix({3}, m));
}

/// fuzz_evt: [decoder][cut] + words; [4][x] + a RAW header.
void evt_seeds(const fs::path& evt) {
  const EventArray ev = test::make_events(7, 60, 640, 480, 4000);
  const std::vector<test::Trigger> tr = {{4010, 0, true}, {4020, 1, false}};
  seed(evt, "evt2", with_prefix({0, 37}, test::encode_evt2(ev, tr)));
  seed(evt, "evt21", with_prefix({1, 37}, test::encode_evt21(ev, false, tr)));
  seed(evt, "evt21_legacy", with_prefix({2, 37}, test::encode_evt21(ev, true, tr)));
  seed(evt, "evt3_vectors", with_prefix({3, 37}, test::encode_evt3(ev, true, tr)));
  seed(evt, "evt3_addr", with_prefix({3, 0}, test::encode_evt3(ev, false, tr)));
  seed(evt, "header_new",
       with_prefix({4, 0},
                   text("% camera_integrator_name Prophesee\n% evt 3.0\n"
                        "% format EVT3;height=720;width=1280\n"
                        "% geometry 1280x720\n% plugin_name hal_plugin_imx636_evk4\n% end\n")));
  seed(evt, "header_old",
       with_prefix({4, 0},
                   text("% date 2020-09-14 14:18:29\n% plugin_name hal_plugin_gen31_fx3\n"
                        "% evt 2.0\n% format EVT21;endianness=legacy;height=480;width=640\n")));
}

/// fuzz_aedat4: [0] + whole files, [1..3] + packet bodies, [4] + infoNode XML.
void aedat4_seeds(const fs::path& ae) {
  const std::vector<test::DvStream> streams = {
      {0, "EVTS", "events", 346, 260}, {1, "IMUS", "imu", 0, 0}, {2, "TRIG", "triggers", 0, 0}};
  const EventArray small = test::make_events(8, 24, 346, 260, 1'600'000'000'000'000, 1e5);
  std::vector<test::DvImu> imu(2);
  imu[0].t_us = small.front().t_ns / 1000;
  imu[0].acc_g[2] = -1.0f;
  imu[1].t_us = imu[0].t_us + 1000;
  imu[1].gyro_dps[0] = 3.0f;
  for (const auto& [name, c] :
       {std::pair{"none", test::Compress::kNone}, std::pair{"lz4", test::Compress::kLz4},
        std::pair{"zstd", test::Compress::kZstd}}) {
    test::Aedat4Builder b(streams, c);
    b.events(0, EventArray(small.begin(), small.begin() + 12));
    b.imu(1, imu);
    b.triggers(2, {imu[0].t_us + 5});
    b.events(0, EventArray(small.begin() + 12, small.end()));
    seed(ae, std::string("file_") + name, with_prefix({0}, b.bytes(true)));
    if (c == test::Compress::kLz4) seed(ae, "file_unclosed", with_prefix({0}, b.bytes(false)));
  }
  seed(ae, "packet_events",
       with_prefix({1}, test::event_packet(EventArray(small.begin(), small.begin() + 6))));
  seed(ae, "packet_imu", with_prefix({2}, test::imu_packet(imu)));
  seed(ae, "packet_triggers", with_prefix({3}, test::trigger_packet({1, 2, 3})));
  seed(ae, "info_node",
       with_prefix({4}, text(test::Aedat4Builder(streams, test::Compress::kNone).xml())));
}

/// fuzz_ecd: [stereo] + events.txt \0 imu.txt \0 groundtruth.txt \0 imu.csv.
void ecd_seeds(const fs::path& ecd) {
  const std::string events =
      "0.000100000 10 20 1\n0.000200000 11 21 0\n# comment\n1.5e-4 12 22 1\n0.000300000 13 23 0\n";
  const std::string imu_txt =
      "0.0001 0.1 -9.8 0.2 0.01 0.02 0.03\n0.0011 0.1 -9.8 0.2 0.01 0.02 0.03\n";
  const std::string gt = "0.0001 1 2 3 0 0 0 1\n0.0002 1.1 2 3 0 0 0.0998 0.995\n";
  const std::string csv =
      "t_ns,ax,ay,az,gx,gy,gz\n100000,0.1,-9.8,0.2,0.01,0.02,0.03\n200000,0,0,0,0,0,0\n";
  const std::string all = events + std::string(1, '\0') + imu_txt + std::string(1, '\0') + gt +
                          std::string(1, '\0') + csv;
  seed(ecd, "mono", with_prefix({0}, text(all)));
  seed(ecd, "stereo", with_prefix({1}, text(all)));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path tmp = fs::temp_directory_path() / "aquaev_make_seeds";
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  bag_seeds(out / "bag_reader", tmp);
  mcap_seeds(out / "mcap_reader", tmp);
  message_seeds(out / "cdr", out / "ros_decoders");
  evt_seeds(out / "evt");
  aedat4_seeds(out / "aedat4");
  ecd_seeds(out / "ecd");
  fs::remove_all(tmp);
  std::printf("wrote %d seeds under %s\n", written, out.string().c_str());
  return 0;
}
