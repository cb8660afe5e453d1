/// Reading throughput and peak memory of the event input path.
///
///   bench_io [--rate EVENTS_PER_S] [--seconds S] [--keep DIR]
///
/// Writes two dvs_msgs bags with io::BagWriter (S seconds and 10 x S seconds of stereo events at
/// the given rate, 1 kHz IMU), then reads each in a fresh process (`bench_io --read BAG`) through
/// open_event_source and reports events/s (per wall second and per CPU second of the reading
/// process, which is single-threaded: the CPU figure is the one-core rate even on a busy machine)
/// and the peak resident memory (VmHWM from /proc/self/status) of both bags and their ratio.
/// Also times the bare decoders (dvs_msgs/EventArray, EVT 3.0) on memory.
/// Target (issue #3): >= 20 M events/s; peak memory must not grow with the bag's length.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <fmt/format.h>
#include <sys/resource.h>

#include "aquaev/core/time.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/ros_messages.hpp"

namespace {

using namespace aquaev;
using Clock = std::chrono::steady_clock;

long vm_hwm_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return -1;
}

double cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Stereo events at `rate` per camera in 30 Hz-ish messages (as DAVIS drivers publish), IMU 1 kHz.
std::uint64_t write_bag(const std::string& path, double rate, double seconds) {
  io::BagWriter w(path);
  std::mt19937 rng(1);
  const TimeNs t0 = 1'700'000'000'000'000'000;
  const TimeNs msg_dt = 33'333'333;
  const auto per_msg = static_cast<int>(rate * to_seconds(msg_dt));
  const auto n_msgs = static_cast<int>(seconds / to_seconds(msg_dt));
  EventArray ev(static_cast<std::size_t>(per_msg));
  std::uint64_t total = 0;
  int imu_k = 0;
  for (int m = 0; m < n_msgs; ++m) {
    const TimeNs tm = t0 + m * msg_dt;
    for (const char* topic : {"/davis_left/events", "/davis_right/events"}) {
      for (int i = 0; i < per_msg; ++i) {
        ev[static_cast<std::size_t>(i)] =
            Event{tm + 1 + (msg_dt - 1) * i / per_msg, static_cast<std::uint16_t>(rng() % 346),
                  static_cast<std::uint16_t>(rng() % 260), (rng() & 1) != 0};
      }
      w.write_events(topic, tm + msg_dt, ev, 346, 260);
      total += ev.size();
    }
    for (; t0 + imu_k * kNsPerMs <= tm + msg_dt; ++imu_k) {
      w.write_imu("/davis_left/imu", ImuSample{t0 + imu_k * kNsPerMs, {0, 0, 9.81}, {}});
    }
  }
  w.close();
  return total;
}

/// Child mode: read one bag, print "events seconds vmhwm_kib packets open_seconds cpu_seconds".
int read_mode(const std::string& path) {
  const auto t0 = Clock::now();
  const double c0 = cpu_seconds();
  auto src = io::open_event_source(path, io::SourceOptions{});
  const double open_s = seconds_since(t0);
  std::uint64_t n = 0, packets = 0;
  while (auto p = src->next()) {
    n += p->left.size() + p->right.size();
    ++packets;
  }
  const double s = seconds_since(t0);
  const double cpu = cpu_seconds() - c0;
  std::printf("%llu %.6f %ld %llu %.6f %.6f\n", static_cast<unsigned long long>(n), s, vm_hwm_kib(),
              static_cast<unsigned long long>(packets), open_s, cpu);
  return 0;
}

struct ReadResult {
  std::uint64_t events = 0, packets = 0;
  double seconds = 0, open_seconds = 0, cpu_seconds = 0;
  long hwm_kib = 0;
};

ReadResult read_fresh(const std::string& self, const std::string& bag) {
  const std::string cmd = fmt::format("'{}' --read '{}'", self, bag);
  std::FILE* f = ::popen(cmd.c_str(), "r");
  ReadResult r;
  if (f == nullptr) return r;
  unsigned long long ev = 0, pk = 0;
  if (std::fscanf(f, "%llu %lf %ld %llu %lf %lf", &ev, &r.seconds, &r.hwm_kib, &pk, &r.open_seconds,
                  &r.cpu_seconds) != 6) {
    r.seconds = -1;
  }
  ::pclose(f);
  r.events = ev;
  r.packets = pk;
  return r;
}

void bench_decoders() {
  // dvs_msgs/EventArray: 100k events per message
  EventArray ev(100'000);
  for (std::size_t i = 0; i < ev.size(); ++i) {
    ev[i] = Event{1'700'000'000'000'000'000 + static_cast<TimeNs>(i) * 100,
                  static_cast<std::uint16_t>(i % 346), static_cast<std::uint16_t>(i % 260),
                  (i & 1) != 0};
  }
  std::vector<std::uint8_t> bytes;
  io::rosmsg::serialize_event_array(bytes, 0, ev.back().t_ns, "", ev, 346, 260);
  EventArray out;
  out.reserve(ev.size());
  const int reps = 200;
  auto t0 = Clock::now();
  for (int r = 0; r < reps; ++r) {
    out.clear();
    io::rosmsg::decode_event_array(bytes, out);
  }
  double s = seconds_since(t0);
  std::printf("decode dvs_msgs/EventArray : %8.1f M events/s\n", reps * 1e-6 * ev.size() / s);

  // EVT 3.0: rows of 12-event vectors (VECT_12 all set), TIME_LOW every row
  std::vector<std::uint16_t> words;
  std::uint32_t t_us = 0;
  for (int row = 0; words.size() < 200'000; ++row) {
    if ((t_us & 0xFFF) == 0)
      words.push_back(static_cast<std::uint16_t>(0x8000 | ((t_us >> 12) & 0xFFF)));
    words.push_back(static_cast<std::uint16_t>(0x6000 | (t_us & 0xFFF)));
    words.push_back(static_cast<std::uint16_t>(row % 480));
    words.push_back(static_cast<std::uint16_t>(0x3000 | 0x0800 | ((row * 7) % 600)));
    words.push_back(0x4FFF);
    words.push_back(0x4FFF);
    ++t_us;
  }
  std::vector<std::uint8_t> payload(words.size() * 2);
  std::memcpy(payload.data(), words.data(), payload.size());
  io::rosmsg::EventPacket pkt;
  pkt.header.stamp_ns = 1'700'000'000'000'000'000;
  pkt.width = 640;
  pkt.height = 480;
  pkt.encoding = "evt3";
  pkt.events = payload;
  io::rosmsg::PacketDecoder dec;
  std::uint64_t n = 0;
  t0 = Clock::now();
  for (int r = 0; r < reps; ++r) {
    out.clear();
    dec.decode(pkt, out);
    n += out.size();
  }
  s = seconds_since(t0);
  std::printf("decode EVT 3.0 (vectors)   : %8.1f M events/s\n", 1e-6 * static_cast<double>(n) / s);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 3 && std::strcmp(argv[1], "--read") == 0) return read_mode(argv[2]);
    double rate = 1e6, seconds = 2.0;
    std::string keep;
    for (int i = 1; i + 1 < argc; i += 2) {
      if (std::strcmp(argv[i], "--rate") == 0) rate = std::atof(argv[i + 1]);
      if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::atof(argv[i + 1]);
      if (std::strcmp(argv[i], "--keep") == 0) keep = argv[i + 1];
    }
    bench_decoders();
    if (!io::bag_support_available()) {
      std::printf("built without rosbag support: bag figures skipped\n");
      return 0;
    }
    const std::filesystem::path dir =
        keep.empty()
            ? std::filesystem::temp_directory_path() / fmt::format("aquaev_bench_io_{}", ::getpid())
            : std::filesystem::path(keep);
    std::filesystem::create_directories(dir);
    const std::string self = std::filesystem::canonical("/proc/self/exe").string();
    std::printf("stereo dvs_msgs bags, %.2g events/s per camera, 30 Hz messages, 1 kHz IMU\n",
                rate);
    std::printf("%-6s %7s %10s %8s %9s %9s %8s %13s %12s %10s\n", "bag", "seconds", "events", "MB",
                "open [s]", "total [s]", "M ev/s", "M ev/s (read)", "M ev/CPU-s", "VmHWM [MB]");
    double hwm[2] = {0, 0};
    for (double len : {seconds, 10 * seconds}) {
      const std::string bag = (dir / fmt::format("bench_{:.0f}s.bag", len)).string();
      const std::uint64_t written = write_bag(bag, rate, len);
      const ReadResult r = read_fresh(self, bag);
      const double ev = static_cast<double>(r.events);
      std::printf("%-6s %7.1f %10llu %8.1f %9.3f %9.3f %8.1f %13.1f %12.1f %10.1f%s\n",
                  len == seconds ? "short" : "long", len, static_cast<unsigned long long>(r.events),
                  static_cast<double>(std::filesystem::file_size(bag)) / 1e6, r.open_seconds,
                  r.seconds, 1e-6 * ev / r.seconds, 1e-6 * ev / (r.seconds - r.open_seconds),
                  1e-6 * ev / r.cpu_seconds, static_cast<double>(r.hwm_kib) / 1024.0,
                  r.events == written ? "" : "  (EVENT COUNT MISMATCH)");
      hwm[len == seconds ? 0 : 1] = static_cast<double>(r.hwm_kib) / 1024.0;
      if (keep.empty()) std::filesystem::remove(bag);
    }
    std::printf("peak memory: short %.1f MB, long (10x) %.1f MB, long/short %.3f (+%.1f MB)\n",
                hwm[0], hwm[1], hwm[0] > 0 ? hwm[1] / hwm[0] : 0.0, hwm[1] - hwm[0]);
    if (keep.empty()) std::filesystem::remove_all(dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_io: %s\n", e.what());
    return 1;
  }
  return 0;
}
