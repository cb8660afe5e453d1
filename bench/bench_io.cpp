/// Reading throughput and peak memory of the event input path.
///
///   bench_io [--rate EVENTS_PER_S] [--seconds S] [--keep DIR] [--formats LIST | --files]
///
/// For each reader (LIST, comma-separated, default all) writes two recordings (S seconds and
/// 10 x S seconds of events at the given rate), then reads each in a fresh process
/// (`bench_io --read PATH [RIGHT]`) through open_event_source and reports events/s (per wall
/// second and per CPU second of the reading process, which is single-threaded: the CPU figure is
/// the one-core rate even on a busy machine) and the peak resident memory (VmHWM from
/// /proc/self/status) of both and their ratio; "(read)" columns leave out opening (the index, a
/// scan, the first message peeked at).
///  - Recordings of topics (stereo dvs_msgs events, 30 Hz messages, 1 kHz IMU): rosbag (ROS1 bag
///    written by io::BagWriter), rosbag-scan (the same with its index removed, as a recording cut
///    off by a power loss leaves it), mcap, mcap-lz4, mcap-zstd, sqlite (rosbag2 folders written by
///    io::Rosbag2Writer).
///  - Event-camera files (--files: only these): evt2, evt21, evt3 (Prophesee RAW, 1280x720),
///    evt3-pair (a stereo pair of RAW files), aedat4-none, aedat4-lz4, aedat4-zstd (AEDAT 4.0,
///    346x260 with IMU), written with the test encoders of tests/unit/io; hdf5-dsec, hdf5-mvsec
///    (HDF5 event files, 640x480, DSEC and MVSEC layouts, uncompressed, written here with the
///    HDF5 C API).
/// Also times the bare decoders on memory: ROS1 and CDR dvs_msgs/EventArray, the EventPacket
/// encodings (EVT 3.0, libcaer, libcaer_cmp) and the EVT 2.0 / 2.1 / 3.0 stream decoders of RAW
/// files.
/// Targets (issues #3, #15): >= 20 M events/s per reader on one core; peak memory must not grow
/// with the recording's length.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>

#include <fmt/format.h>
#include <sys/resource.h>
#if AQUAEV_HAVE_HDF5
#include <hdf5.h>
#endif

#include "aquaev/core/time.hpp"
#include "aquaev/io/bag_writer.hpp"
#include "aquaev/io/cdr.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/prophesee.hpp"
#include "aquaev/io/ros_messages.hpp"
#include "aquaev/io/rosbag2_reader.hpp"
#include "aquaev/io/rosbag2_writer.hpp"

#include "aedat4_writer.hpp"
#include "evt_encode.hpp"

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

/// Stereo events at `rate` per camera in 30 Hz-ish messages (as DAVIS drivers publish), IMU 1 kHz,
/// through a BagWriter or a Rosbag2Writer (the same calls).
template <class Writer>
std::uint64_t write_content(Writer& w, double rate, double seconds) {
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
      w.write_imu("/davis_left/imu",
                  ImuSample{t0 + imu_k * kNsPerMs, {0, 0, 9.81}, Eigen::Vector3d::Zero()});
    }
  }
  w.close();
  return total;
}

/// Removes a ROS1 bag's index (index_pos = 0 and the file cut after the last chunk's records):
/// what a recorder leaves when the power goes.
void drop_index(const std::string& path) {
  std::vector<char> b(std::filesystem::file_size(path));
  std::ifstream(path, std::ios::binary).read(b.data(), static_cast<std::streamsize>(b.size()));
  const std::string key = "index_pos=";
  const auto at = std::search(b.begin(), b.end(), key.begin(), key.end());
  if (at == b.end()) throw std::runtime_error("no index_pos field");
  std::uint64_t index_pos = 0;
  std::memcpy(&index_pos, &*(at + 10), 8);
  std::fill(at + 10, at + 18, 0);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(b.data(), static_cast<std::streamsize>(index_pos));
}

#if AQUAEV_HAVE_HDF5
/// An HDF5 event file written block by block through the HDF5 C API, in the layouts
/// src/io/hdf5_source.cpp reads: DSEC (events/{x,y,t,p}: uint16, uint16, uint32 [us after the
/// scalar int64 t_offset], uint8) or MVSEC (davis/left/events, N x 4 float64: x, y, t [s], p =
/// -1/+1). Chunked (64 k rows), uncompressed, extended per block: the writer's memory stays small.
class Hdf5EventWriter {
 public:
  static constexpr std::int64_t kTOffsetUs = 1'600'000'000'000'000;  // DSEC t_offset
  static constexpr double kMvsecT0 = 1.5e9;                          // MVSEC epoch seconds

  Hdf5EventWriter(const std::string& path, bool mvsec) : mvsec_(mvsec) {
    file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file_ < 0) throw std::runtime_error("cannot create " + path);
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    if (mvsec_) {
      sets_[0] = create(lcpl, "davis/left/events", H5T_IEEE_F64LE, 4);
    } else {
      sets_[0] = create(lcpl, "events/x", H5T_STD_U16LE, 0);
      sets_[1] = create(lcpl, "events/y", H5T_STD_U16LE, 0);
      sets_[2] = create(lcpl, "events/t", H5T_STD_U32LE, 0);
      sets_[3] = create(lcpl, "events/p", H5T_STD_U8LE, 0);
      const hid_t scalar = H5Screate(H5S_SCALAR);
      const hid_t off = H5Dcreate2(file_, "t_offset", H5T_STD_I64LE, scalar, H5P_DEFAULT,
                                   H5P_DEFAULT, H5P_DEFAULT);
      H5Dwrite(off, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &kTOffsetUs);
      H5Dclose(off);
      H5Sclose(scalar);
    }
    H5Pclose(lcpl);
  }
  ~Hdf5EventWriter() {
    for (const hid_t d : sets_) {
      if (d >= 0) H5Dclose(d);
    }
    H5Fclose(file_);
  }
  Hdf5EventWriter(const Hdf5EventWriter&) = delete;
  Hdf5EventWriter& operator=(const Hdf5EventWriter&) = delete;

  /// Appends events whose times are microseconds after t_offset (DSEC) or kMvsecT0 (MVSEC).
  void append(const EventArray& ev) {
    const std::size_t n = ev.size();
    if (mvsec_) {
      std::vector<double> rows(4 * n);
      for (std::size_t i = 0; i < n; ++i) {
        rows[4 * i] = ev[i].x;
        rows[4 * i + 1] = ev[i].y;
        rows[4 * i + 2] = kMvsecT0 + 1e-9 * static_cast<double>(ev[i].t_ns);
        rows[4 * i + 3] = ev[i].polarity ? 1.0 : -1.0;
      }
      put(sets_[0], n, 4, H5T_NATIVE_DOUBLE, rows.data());
    } else {
      std::vector<std::uint16_t> x(n), y(n);
      std::vector<std::uint32_t> t(n);
      std::vector<std::uint8_t> p(n);
      for (std::size_t i = 0; i < n; ++i) {
        x[i] = ev[i].x;
        y[i] = ev[i].y;
        t[i] = static_cast<std::uint32_t>(ev[i].t_ns / kNsPerUs);
        p[i] = ev[i].polarity ? 1 : 0;
      }
      put(sets_[0], n, 0, H5T_NATIVE_UINT16, x.data());
      put(sets_[1], n, 0, H5T_NATIVE_UINT16, y.data());
      put(sets_[2], n, 0, H5T_NATIVE_UINT32, t.data());
      put(sets_[3], n, 0, H5T_NATIVE_UINT8, p.data());
    }
    rows_ += n;
  }

 private:
  /// An empty, unlimited, chunked dataset of rows (cols 0: 1-D).
  hid_t create(hid_t lcpl, const char* name, hid_t type, hsize_t cols) {
    const int rank = cols == 0 ? 1 : 2;
    const hsize_t dims[2] = {0, cols}, max[2] = {H5S_UNLIMITED, cols}, chunk[2] = {65536, cols};
    const hid_t space = H5Screate_simple(rank, dims, max);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, rank, chunk);
    const hid_t d = H5Dcreate2(file_, name, type, space, lcpl, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    H5Sclose(space);
    if (d < 0) throw std::runtime_error(std::string("cannot create dataset ") + name);
    return d;
  }
  void put(hid_t d, std::size_t n, hsize_t cols, hid_t mem_type, const void* data) const {
    const int rank = cols == 0 ? 1 : 2;
    const hsize_t size[2] = {rows_ + n, cols}, start[2] = {rows_, 0}, count[2] = {n, cols};
    H5Dset_extent(d, size);
    const hid_t file_space = H5Dget_space(d);
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t mem = H5Screate_simple(rank, count, nullptr);
    const herr_t r = H5Dwrite(d, mem_type, mem, file_space, H5P_DEFAULT, data);
    H5Sclose(mem);
    H5Sclose(file_space);
    if (r < 0) throw std::runtime_error("H5Dwrite failed");
  }
  bool mvsec_;
  hid_t file_ = -1;
  hid_t sets_[4] = {-1, -1, -1, -1};
  hsize_t rows_ = 0;
};
#endif

/// Writes `seconds` of events at `rate` (1280x720 RAW / 346x260 AEDAT4 / 640x480 HDF5), chunk by
/// chunk so the writer's memory stays small; returns the events written.
std::uint64_t write_camera_file(const std::string& path, const std::string& kind, double rate,
                                double seconds, std::uint32_t seed) {
  const bool aedat = kind.rfind("aedat4", 0) == 0, h5 = kind.rfind("hdf5", 0) == 0;
  const int w = aedat ? 346 : h5 ? 640 : 1280, h = aedat ? 260 : h5 ? 480 : 720;
  const std::int64_t t0_us = aedat ? 1'600'000'000'000'000 : 1000;
  const auto chunk_us = static_cast<std::int64_t>(20'000);  // 20 ms per chunk / packet
  const auto per_chunk = static_cast<std::size_t>(rate * 0.02);
  const auto chunks = static_cast<std::int64_t>(seconds / 0.02);
  std::ofstream raw;
  std::unique_ptr<io::test::Aedat4StreamWriter> ae;
#if AQUAEV_HAVE_HDF5
  std::unique_ptr<Hdf5EventWriter> hw;
  if (h5) hw = std::make_unique<Hdf5EventWriter>(path, kind == "hdf5-mvsec");
#else
  if (h5) throw std::runtime_error("built without HDF5");
#endif
  if (aedat) {
    const auto c = kind == "aedat4-none"  ? io::test::Compress::kNone
                   : kind == "aedat4-lz4" ? io::test::Compress::kLz4
                                          : io::test::Compress::kZstd;
    ae = std::make_unique<io::test::Aedat4StreamWriter>(
        path,
        std::vector<io::test::DvStream>{{0, "EVTS", "events", w, h}, {1, "IMUS", "imu", 0, 0}}, c);
  } else if (!h5) {
    raw.open(path, std::ios::binary);
    raw << (kind == "evt2" ? "% evt 2.0\n% format EVT2;height=720;width=1280\n"
            : kind == "evt21"
                ? "% evt 2.1\n% format EVT21;endianness=legacy;height=720;width=1280\n"
                : "% evt 3.0\n% format EVT3;height=720;width=1280\n")
        << "% end\n";
  }
  std::uint64_t total = 0;
  for (std::int64_t k = 0; k < chunks; ++k) {
    // events of [t0 + k * 20 ms, t0 + (k + 1) * 20 ms)
    EventArray ev = io::test::make_events(seed + static_cast<std::uint32_t>(k), per_chunk, w, h,
                                          t0_us + k * chunk_us, rate);
    while (!ev.empty() && ev.back().t_ns >= (t0_us + (k + 1) * chunk_us) * 1000) ev.pop_back();
    total += ev.size();
#if AQUAEV_HAVE_HDF5
    if (hw) {
      hw->append(ev);
      continue;
    }
#endif
    if (ae) {
      ae->events(0, ev);
      std::vector<io::test::DvImu> imu(20);
      for (int i = 0; i < 20; ++i) {
        imu[static_cast<std::size_t>(i)].t_us = t0_us + k * chunk_us + i * 1000;
        imu[static_cast<std::size_t>(i)].acc_g[2] = -1.0f;
      }
      ae->imu(1, imu);
    } else {
      const auto words = kind == "evt2"    ? io::test::encode_evt2(ev)
                         : kind == "evt21" ? io::test::encode_evt21(ev, true)
                                           : io::test::encode_evt3(ev, true);
      raw.write(reinterpret_cast<const char*>(words.data()),
                static_cast<std::streamsize>(words.size()));
    }
  }
  return total;
}

bool is_camera_file(const std::string& format) {
  return format.rfind("evt", 0) == 0 || format.rfind("aedat4", 0) == 0 ||
         format.rfind("hdf5", 0) == 0;
}

/// Writes the recording of one format at `path` (and `right` for evt3-pair); returns the events
/// written and sets `bytes` (both files).
std::uint64_t write_format(const std::string& format, const std::string& path,
                           const std::string& right, double rate, double seconds,
                           std::uint64_t& bytes) {
  std::uint64_t n = 0;
  if (is_camera_file(format)) {
    const bool pair = format == "evt3-pair";
    n = write_camera_file(path, pair ? "evt3" : format, rate, seconds, 1);
    bytes = std::filesystem::file_size(path);
    if (pair) {
      n += write_camera_file(right, "evt3", rate, seconds, 1000);
      bytes += std::filesystem::file_size(right);
    }
    return n;
  }
  if (format == "rosbag" || format == "rosbag-scan") {
    io::BagWriter w(path);
    n = write_content(w, rate, seconds);
    if (format == "rosbag-scan") drop_index(path);
    bytes = std::filesystem::file_size(path);
    return n;
  }
  io::Rosbag2WriterOptions o;
  o.storage = format == "sqlite" ? "sqlite3" : "mcap";
  if (format == "mcap-lz4") o.chunk_compression = "lz4";
  if (format == "mcap-zstd") o.chunk_compression = "zstd";
  io::Rosbag2Writer w(path, o);
  n = write_content(w, rate, seconds);
  bytes = std::filesystem::file_size(w.file());
  return n;
}

/// Child mode: read one recording (with a right file: a stereo pair of camera files), print
/// "events seconds vmhwm_kib packets open_seconds cpu_seconds open_cpu_seconds".
int read_mode(const std::string& path, const std::string& right = "") {
  const auto t0 = Clock::now();
  const double c0 = cpu_seconds();
  io::SourceOptions opt;
  opt.right_file = right;
  auto src = io::open_event_source(path, opt);
  const double open_s = seconds_since(t0);
  const double open_cpu = cpu_seconds() - c0;
  std::uint64_t n = 0, packets = 0;
  while (auto p = src->next()) {
    n += p->left.size() + p->right.size();
    ++packets;
  }
  const double s = seconds_since(t0);
  const double cpu = cpu_seconds() - c0;
  std::printf("%llu %.6f %ld %llu %.6f %.6f %.6f\n", static_cast<unsigned long long>(n), s,
              vm_hwm_kib(), static_cast<unsigned long long>(packets), open_s, cpu, open_cpu);
  return 0;
}

struct ReadResult {
  std::uint64_t events = 0, packets = 0;
  double seconds = 0, open_seconds = 0, cpu_seconds = 0, open_cpu_seconds = 0;
  long hwm_kib = 0;
};

ReadResult read_fresh(const std::string& self, const std::string& path,
                      const std::string& right = "") {
  const std::string cmd = right.empty() ? fmt::format("'{}' --read '{}'", self, path)
                                        : fmt::format("'{}' --read '{}' '{}'", self, path, right);
  std::FILE* f = ::popen(cmd.c_str(), "r");
  ReadResult r;
  if (f == nullptr) return r;
  unsigned long long ev = 0, pk = 0;
  if (std::fscanf(f, "%llu %lf %ld %llu %lf %lf %lf", &ev, &r.seconds, &r.hwm_kib, &pk,
                  &r.open_seconds, &r.cpu_seconds, &r.open_cpu_seconds) != 7) {
    r.seconds = -1;
  }
  ::pclose(f);
  r.events = ev;
  r.packets = pk;
  return r;
}

/// One decoder line: M events per wall second and per CPU second of this single-threaded process.
void report(const char* what, double mevents, double wall_s, double cpu_s) {
  std::printf("decode %-30s: %8.1f M events/s, %8.1f M events/CPU-s\n", what, mevents / wall_s,
              mevents / cpu_s);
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
  double c0 = cpu_seconds();
  for (int r = 0; r < reps; ++r) {
    out.clear();
    io::rosmsg::decode_event_array(bytes, out);
  }
  double s = seconds_since(t0);
  report("dvs_msgs/EventArray (ROS1)", reps * 1e-6 * ev.size(), s, cpu_seconds() - c0);
  io::cdr::serialize_event_array(bytes, ev.back().t_ns, "", ev, 346, 260);
  t0 = Clock::now();
  c0 = cpu_seconds();
  for (int r = 0; r < reps; ++r) {
    out.clear();
    io::cdr::decode_event_array(bytes, out);
  }
  s = seconds_since(t0);
  report("dvs_msgs/msg/EventArray (CDR)", reps * 1e-6 * ev.size(), s, cpu_seconds() - c0);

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
  c0 = cpu_seconds();
  for (int r = 0; r < reps; ++r) {
    out.clear();
    dec.decode(pkt, out);
    n += out.size();
  }
  s = seconds_since(t0);
  report("EVT 3.0 (vectors)", 1e-6 * static_cast<double>(n), s, cpu_seconds() - c0);

  // libcaer: 8-byte polarity events; libcaer_cmp: TIME_LOW every 8 events, ADDR_X + VECT_8 rows
  std::vector<std::uint8_t> caer(100'000 * 8);
  for (std::uint32_t i = 0; i < 100'000; ++i) {
    const std::uint32_t data = (i % 346) << 17 | (i % 260) << 2 | (i & 1) << 1 | 1;
    const std::uint32_t t = i / 4;
    std::memcpy(caer.data() + 8 * i, &data, 4);
    std::memcpy(caer.data() + 8 * i + 4, &t, 4);
  }
  std::vector<std::uint16_t> cmp;
  for (std::uint32_t row = 0; cmp.size() < 200'000; ++row) {
    if ((row & 0xFFF) == 0) cmp.push_back(static_cast<std::uint16_t>((row >> 12) & 0xFFF));
    cmp.push_back(static_cast<std::uint16_t>(0x1000 | (row & 0xFFF)));
    cmp.push_back(static_cast<std::uint16_t>(0x2000 | (row % 346)));
    cmp.push_back(static_cast<std::uint16_t>(0x4000 | 0x0800 | ((row * 8) % 240)));
    cmp.push_back(0x50FF);
    cmp.push_back(static_cast<std::uint16_t>(0x3000 | ((row * 3) % 260)));
  }
  std::vector<std::uint8_t> cmp_bytes(cmp.size() * 2);
  std::memcpy(cmp_bytes.data(), cmp.data(), cmp_bytes.size());
  for (const auto& [name, words_of] :
       {std::pair<const char*, const std::vector<std::uint8_t>*>{"libcaer", &caer},
        {"libcaer_cmp", &cmp_bytes}}) {
    pkt.encoding = name;
    pkt.width = 346;
    pkt.height = 260;
    pkt.time_base = 1'700'000'000'000'000'000;
    pkt.events = *words_of;
    io::rosmsg::PacketDecoder d;
    n = 0;
    t0 = Clock::now();
    c0 = cpu_seconds();
    for (int r = 0; r < reps; ++r) {
      out.clear();
      d.decode(pkt, out);
      n += out.size();
    }
    s = seconds_since(t0);
    report(name, 1e-6 * static_cast<double>(n), s, cpu_seconds() - c0);
  }
}

/// Bare EVT decoders on memory: 1 s of events at 2 M/s encoded once, decoded in 128 kB blocks.
void bench_evt_decoders() {
  const EventArray ev = io::test::make_events(3, 2'000'000, 1280, 720, 1000, 2e6);
  for (const auto enc : {io::prophesee::Encoding::kEvt2, io::prophesee::Encoding::kEvt21Legacy,
                         io::prophesee::Encoding::kEvt3}) {
    const auto words = enc == io::prophesee::Encoding::kEvt2   ? io::test::encode_evt2(ev)
                       : enc == io::prophesee::Encoding::kEvt3 ? io::test::encode_evt3(ev, true)
                                                               : io::test::encode_evt21(ev, true);
    EventArray out;
    out.reserve(1 << 20);
    io::DecodeCounts c;
    const int reps = 5;
    const auto t0 = Clock::now();
    const double c0 = cpu_seconds();
    for (int r = 0; r < reps; ++r) {
      io::prophesee::StreamDecoder d(enc);
      for (std::size_t at = 0; at < words.size(); at += 128 << 10) {
        out.clear();
        d.decode({words.data() + at, std::min<std::size_t>(128 << 10, words.size() - at)},
                 io::prophesee::Sink{&out, 1280, 720, true, &c});
      }
    }
    const double s = seconds_since(t0), cpu = cpu_seconds() - c0;
    const double n = static_cast<double>(c.on + c.off);
    report(fmt::format("{} stream (RAW)", io::prophesee::to_string(enc)).c_str(), 1e-6 * n, s, cpu);
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 3 && std::strcmp(argv[1], "--read") == 0) return read_mode(argv[2]);
    if (argc == 4 && std::strcmp(argv[1], "--read") == 0) return read_mode(argv[2], argv[3]);
    const std::string bags = "rosbag,rosbag-scan,mcap,mcap-lz4,mcap-zstd,sqlite";
    const std::string files =
        "evt2,evt21,evt3,evt3-pair,aedat4-none,aedat4-lz4,aedat4-zstd,hdf5-dsec,hdf5-mvsec";
    double rate = 1e6, seconds = 2.0;
    std::string keep, list = bags + "," + files;
    for (int i = 1; i < argc; ++i) {
      if (std::strcmp(argv[i], "--files") == 0) list = files;
      if (i + 1 == argc) break;
      if (std::strcmp(argv[i], "--rate") == 0) rate = std::atof(argv[i + 1]);
      if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::atof(argv[i + 1]);
      if (std::strcmp(argv[i], "--keep") == 0) keep = argv[i + 1];
      if (std::strcmp(argv[i], "--formats") == 0) list = argv[i + 1];
    }
    bench_decoders();
    bench_evt_decoders();
    std::vector<std::string> formats;
    for (std::size_t a = 0; a <= list.size();) {
      const std::size_t b = std::min(list.find(',', a), list.size());
      if (b > a) formats.push_back(list.substr(a, b - a));
      a = b + 1;
    }
    const std::filesystem::path dir =
        keep.empty()
            ? std::filesystem::temp_directory_path() / fmt::format("aquaev_bench_io_{}", ::getpid())
            : std::filesystem::path(keep);
    std::filesystem::create_directories(dir);
    const std::string self = std::filesystem::canonical("/proc/self/exe").string();
    std::printf(
        "%.2g events/s per camera; recordings of topics: stereo dvs_msgs, 30 Hz messages, 1 kHz "
        "IMU; camera files: 20 ms chunks\n",
        rate);
    std::printf("%-12s %-6s %7s %10s %8s %9s %9s %8s %13s %11s %13s %10s\n", "format", "length",
                "seconds", "events", "MB", "open [s]", "total [s]", "M ev/s", "M ev/s (read)",
                "M ev/CPU-s", "(read) CPU-s", "VmHWM [MB]");
    for (const std::string& format : formats) {
      if ((format == "rosbag" || format == "rosbag-scan") && !io::bag_support_available()) {
        std::printf("%-12s skipped: built without rosbag support (the writer)\n", format.c_str());
        continue;
      }
      if (format.rfind("hdf5", 0) == 0 && !AQUAEV_HAVE_HDF5) {
        std::printf("%-12s skipped: built without HDF5\n", format.c_str());
        continue;
      }
      if (format == "sqlite" && !io::rosbag2_sqlite_available()) {
        std::printf("%-12s skipped: built without libsqlite3\n", format.c_str());
        continue;
      }
      double hwm[2] = {0, 0};
      for (double len : {seconds, 10 * seconds}) {
        const std::string ext = format.rfind("rosbag", 0) == 0   ? ".bag"
                                : format.rfind("evt", 0) == 0    ? ".raw"
                                : format.rfind("aedat4", 0) == 0 ? ".aedat4"
                                : format.rfind("hdf5", 0) == 0   ? ".h5"
                                                                 : "";  // a rosbag2 folder
        const std::string path =
            (dir / fmt::format("bench_{}_{:.0f}s{}", format, len, ext)).string();
        const std::string right =
            format == "evt3-pair"
                ? (dir / fmt::format("bench_{}_{:.0f}s_right{}", format, len, ext)).string()
                : "";
        std::uint64_t bytes = 0;
        const std::uint64_t written = write_format(format, path, right, rate, len, bytes);
        const ReadResult r = read_fresh(self, path, right);
        const double ev = static_cast<double>(r.events);
        std::printf(
            "%-12s %-6s %7.1f %10llu %8.1f %9.3f %9.3f %8.1f %13.1f %11.1f %13.1f %10.1f%s\n",
            format.c_str(), len == seconds ? "short" : "long", len,
            static_cast<unsigned long long>(r.events), static_cast<double>(bytes) / 1e6,
            r.open_seconds, r.seconds, 1e-6 * ev / r.seconds,
            1e-6 * ev / (r.seconds - r.open_seconds), 1e-6 * ev / r.cpu_seconds,
            1e-6 * ev / (r.cpu_seconds - r.open_cpu_seconds),
            static_cast<double>(r.hwm_kib) / 1024.0,
            r.events == written ? "" : "  (EVENT COUNT MISMATCH)");
        std::fflush(stdout);
        hwm[len == seconds ? 0 : 1] = static_cast<double>(r.hwm_kib) / 1024.0;
        if (keep.empty()) {
          std::filesystem::remove_all(path);
          if (!right.empty()) std::filesystem::remove(right);
        }
      }
      std::printf(
          "%-12s peak memory: short %.1f MB, long (10x) %.1f MB, long/short %.3f (%+.1f MB)\n",
          format.c_str(), hwm[0], hwm[1], hwm[0] > 0 ? hwm[1] / hwm[0] : 0.0, hwm[1] - hwm[0]);
    }
    if (keep.empty()) std::filesystem::remove_all(dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_io: %s\n", e.what());
    return 1;
  }
  return 0;
}
