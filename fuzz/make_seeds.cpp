/// Writes the seed corpora of the fuzz targets (fuzz/corpus/<target>/, kept in the tree):
///   fuzz_make_seeds OUT_DIR
/// Small recordings written by our own writers (ROS1 bag, MCAP in every variant) and serialised
/// messages with the selector byte of fuzz_cdr / fuzz_ros_decoders. No real data: the files in
/// ../shared/data stay outside the tree.

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/cdr.hpp"
#include "aquaev/io/ros_messages.hpp"
#include "aquaev/io/rosbag2_writer.hpp"

#include "../src/io/decompress.hpp"

namespace fs = std::filesystem;
using namespace aquaev;
using namespace aquaev::io;

namespace {

constexpr TimeNs kT0 = 1'700'000'000'000'000'000;

std::vector<char> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void spill(const fs::path& p, const void* data, std::size_t n) {
  std::ofstream(p, std::ios::binary)
      .write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
}
void seed(const fs::path& dir, const std::string& name, std::uint8_t selector,
          const std::vector<std::uint8_t>& msg) {
  std::vector<std::uint8_t> b{selector};
  b.insert(b.end(), msg.begin(), msg.end());
  spill(dir / name, b.data(), b.size());
}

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
  for (const char* d : {"bag_reader", "mcap_reader", "cdr", "ros_decoders"})
    fs::create_directories(out / d);

  // ROS1 bags: closed, unindexed (index_pos 0, no index), cut inside its chunk.
  if (bag_support_available()) {
    {
      BagWriter w((tmp / "a.bag").string());
      content(w);
    }
    auto b = slurp(tmp / "a.bag");
    spill(out / "bag_reader" / "closed.bag", b.data(), b.size());
    const std::string key = "index_pos=";
    auto at = std::search(b.begin(), b.end(), key.begin(), key.end());
    std::uint64_t index_pos = 0;
    std::memcpy(&index_pos, &*(at + 10), 8);
    std::fill(at + 10, at + 18, 0);
    spill(out / "bag_reader" / "unindexed.bag", b.data(), index_pos);
    spill(out / "bag_reader" / "cut.bag", b.data(), index_pos - 300);
  }

  // MCAP: chunked (none, lz4, zstd), unchunked, without summary, per-message zstd, cut.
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
    spill(out / "mcap_reader" / (std::string(v.name) + ".mcap"), b.data(), b.size());
    if (std::string(v.name) == "chunked")
      spill(out / "mcap_reader" / "cut.mcap", b.data(), b.size() * 2 / 3);
  }

  // CDR messages (fuzz_cdr selectors) and ROS1 messages (fuzz_ros_decoders selectors).
  std::vector<std::uint8_t> m;
  cdr::serialize_event_array(m, kT0, "left", ramp(kT0, 20), 40, 30);
  seed(out / "cdr", "event_array", 0, m);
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
    seed(out / "cdr", "packet_" + enc, 1, m);
    std::vector<std::uint8_t> z;
    detail::compress("zstd", m, z);
    seed(out / "cdr", "zstd_packet_" + enc, 6, z);
    rosmsg::serialize_event_packet(m, p);
    seed(out / "ros_decoders", "packet_" + enc, 1, m);
    seed(out / "ros_decoders", "payload_" + enc, static_cast<std::uint8_t>(4 + k++), payload);
  }
  cdr::serialize_imu(m, "imu", ImuSample{kT0, {1, 2, 3}, {4, 5, 6}});
  seed(out / "cdr", "imu", 2, m);
  cdr::serialize_pose_stamped(m, "world",
                              PoseStamped{kT0, {1, 2, 3}, Eigen::Quaterniond::Identity()});
  seed(out / "cdr", "pose", 3, m);
  rosmsg::serialize_event_array(m, 1, kT0, "left", ramp(kT0, 20), 40, 30);
  seed(out / "ros_decoders", "event_array", 0, m);
  rosmsg::serialize_imu(m, 1, "imu", ImuSample{kT0, {1, 2, 3}, {4, 5, 6}});
  seed(out / "ros_decoders", "imu", 2, m);
  rosmsg::serialize_pose_stamped(m, 1, "world",
                                 PoseStamped{kT0, {1, 2, 3}, Eigen::Quaterniond::Identity()});
  seed(out / "ros_decoders", "pose", 3, m);
  fs::remove_all(tmp);
  std::printf("seeds written to %s\n", out.string().c_str());
  return 0;
}
