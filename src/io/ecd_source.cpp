/// Event Camera Dataset folders (Mueggler et al.): events.txt `t x y p`, imu.txt
/// `t ax ay az gx gy gz`, groundtruth.txt `t px py pz qx qy qz qw`, times in seconds. Stereo:
/// left/ and right/ sub-folders each with events.txt (imu.txt, groundtruth.txt at the top or in
/// left/). Files are read in blocks; memory does not grow with their length. info() gives the
/// time span of the event files (their first and last lines) and the sensor size from the header of
/// the first frame image (images.txt / images/*.png), which ECD folders carry; without frames
/// the size is unknown (0) and `aquaev inspect` measures the events' extent instead.

#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/ecd.hpp"
#include "aquaev/io/packetizer.hpp"

#include "sources.hpp"
#include "text_reader.hpp"

namespace aquaev::io::detail {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kEventsPerRead = 16384;  // event lines per read_more()

/// One events.txt being read.
struct EventFile {
  std::unique_ptr<LineReader> reader;
  bool ended = false;
  TimeNs last_t = std::numeric_limits<TimeNs>::min();
  std::uint64_t out_of_bounds = 0;

  /// Reads up to max_lines events with t <= until into out; false at the end.
  bool read(EventArray& out, std::size_t max_lines, TimeNs until) {
    EventFields f;
    for (std::size_t i = 0; i < max_lines && !ended && last_t <= until; ++i) {
      if (!next_event(*reader, f)) {
        ended = true;
        break;
      }
      const auto [t, x, y, p] = f;
      Event e;
      e.t_ns = t;
      if (x < 0 || y < 0 || x > 0xFFFF || y > 0xFFFF) {
        ++out_of_bounds;
        continue;
      }
      e.x = static_cast<std::uint16_t>(x);
      e.y = static_cast<std::uint16_t>(y);
      e.polarity = p > 0;
      out.push_back(e);
      last_t = std::max(last_t, e.t_ns);
    }
    return !ended;
  }
};

/// The times of the first and last data lines of a text file (nullopt when it has none).
std::optional<std::pair<TimeNs, TimeNs>> first_last_time(const fs::path& path) {
  constexpr long kTailBytes = 1 << 16;  // the last data line lies in the last 64 kB
  std::string_view line;
  LineReader head(path);
  if (!head.next(line)) return std::nullopt;
  const TimeNs first = Fields(line, head).time();
  const auto size = static_cast<long>(fs::file_size(path));
  LineReader tail(path, std::max(0L, size - kTailBytes));
  std::string last;
  while (tail.next(line)) last.assign(line);
  if (last.empty()) return std::pair{first, first};
  return std::pair{first, Fields(last, tail).time()};
}

/// Width and height from a PNG file's IHDR chunk; nullopt when it is not a PNG.
std::optional<std::pair<int, int>> png_size(const fs::path& path) {
  std::FILE* f = std::fopen(path.string().c_str(), "rb");
  if (f == nullptr) return std::nullopt;
  unsigned char h[24];
  const std::size_t n = std::fread(h, 1, sizeof h, f);
  std::fclose(f);
  static constexpr unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n < sizeof h || std::memcmp(h, kSig, 8) != 0 || std::memcmp(h + 12, "IHDR", 4) != 0)
    return std::nullopt;
  const auto be = [&](int at) {
    return static_cast<int>((std::uint32_t{h[at]} << 24) | (std::uint32_t{h[at + 1]} << 16) |
                            (std::uint32_t{h[at + 2]} << 8) | std::uint32_t{h[at + 3]});
  };
  return std::pair{be(16), be(20)};
}

/// The sensor size from the first frame of an ECD folder (images.txt `t images/x.png`, else any
/// images/*.png); nullopt without frames.
std::optional<std::pair<int, int>> frame_size(const fs::path& dir) {
  if (fs::is_regular_file(dir / "images.txt")) {
    LineReader r(dir / "images.txt");
    std::string_view line;
    if (r.next(line)) {
      Fields f(line, r);
      (void)f.time();
      if (auto s = png_size(dir / std::string(f.token()))) return s;
    }
  }
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir / "images", ec)) {
    if (e.path().extension() == ".png") return png_size(e.path());
  }
  return std::nullopt;
}

ImuSample parse_imu(std::string_view line, const LineReader& r) {
  Fields f(line, r);
  ImuSample s;
  s.t_ns = f.time();
  for (int i = 0; i < 3; ++i) s.acc[i] = f.number();
  for (int i = 0; i < 3; ++i) s.gyro[i] = f.number();
  return s;
}

PoseStamped parse_pose(std::string_view line, const LineReader& r) {
  Fields f(line, r);
  PoseStamped p;
  p.t_ns = f.time();
  for (int i = 0; i < 3; ++i) p.p_w_b[i] = f.number();
  const double qx = f.number(), qy = f.number(), qz = f.number(), qw = f.number();
  p.q_w_b = Eigen::Quaterniond(qw, qx, qy, qz);
  return p;
}

struct Layout {
  fs::path left, right, imu, gt;  // empty = absent
  int width = 0, height = 0;      // from the first frame image (0 = unknown)
};

Layout find_layout(const fs::path& root) {
  Layout l;
  if (fs::is_regular_file(root / "events.txt")) {
    l.left = root / "events.txt";
  } else if (fs::is_regular_file(root / "left" / "events.txt")) {
    l.left = root / "left" / "events.txt";
    if (fs::is_regular_file(root / "right" / "events.txt")) l.right = root / "right" / "events.txt";
  } else {
    throw InputError(fmt::format("{}: no events.txt (nor left/events.txt)", root.string()));
  }
  for (const fs::path& dir : {root, l.left.parent_path()}) {
    if (l.imu.empty() && fs::is_regular_file(dir / "imu.txt")) l.imu = dir / "imu.txt";
    if (l.gt.empty() && fs::is_regular_file(dir / "groundtruth.txt"))
      l.gt = dir / "groundtruth.txt";
  }
  for (const fs::path& dir : {l.left.parent_path(), root}) {
    if (const auto s = frame_size(dir)) {
      l.width = s->first;
      l.height = s->second;
      break;
    }
  }
  return l;
}

class EcdSource final : public PacketizedSource {
 public:
  EcdSource(const std::string& path, const SourceOptions& options) : opt_(options) {
    const Layout l = find_layout(path);
    left_.reader = std::make_unique<LineReader>(l.left);
    if (!l.right.empty() && !opt_.right_topic.empty()) {
      right_.reader = std::make_unique<LineReader>(l.right);
    } else {
      right_.ended = true;
    }
    if (!l.imu.empty() && !opt_.imu_topic.empty()) {
      imu_ = std::make_unique<LineReader>(l.imu);
    }
    if (!l.gt.empty() && opt_.gt_topic != "none") gt_ = std::make_unique<LineReader>(l.gt);
    info_.format = "ecd";
    info_.left_name = l.left.string();
    info_.right_name = right_.reader ? l.right.string() : "";
    info_.imu_name = imu_ ? l.imu.string() : "";
    info_.gt_name = gt_ ? l.gt.string() : "";
    info_.has_right = right_.reader != nullptr;
    info_.has_imu = imu_ != nullptr;
    info_.has_ground_truth = gt_ != nullptr;
    info_.width = l.width;
    info_.height = l.height;
    for (const fs::path& p : {l.left, right_.reader ? l.right : fs::path()}) {
      if (p.empty()) continue;
      if (const auto span = first_last_time(p)) {
        const bool first = info_.t_begin_ns == 0 && info_.t_end_ns == 0;
        info_.t_begin_ns = first ? span->first : std::min(info_.t_begin_ns, span->first);
        info_.t_end_ns = first ? span->second : std::max(info_.t_end_ns, span->second);
      }
    }
    info_.summary = fmt::format(
        "ecd {}: left {}, {}, IMU {}, ground truth {}, sensor {}", path, info_.left_name,
        info_.has_right ? "right " + info_.right_name : "monocular",
        info_.has_imu ? info_.imu_name : "none", info_.has_ground_truth ? info_.gt_name : "none",
        l.width > 0 ? fmt::format("{}x{} (first frame image)", l.width, l.height)
                    : std::string("size unknown (no frame images)"));
    pk_ = std::make_unique<Packetizer>(opt_, info_.has_right, info_.has_imu);
  }

  [[nodiscard]] SourceStats stats() const override {
    SourceStats s = pk_->stats();
    s.dropped_out_of_bounds += left_.out_of_bounds + right_.out_of_bounds;
    return s;
  }

 private:
  /// One block of left events, then right/IMU/GT up to the left's latest time.
  bool read_more() override {
    bool more = false;
    if (!left_.ended) {
      scratch_.clear();
      more |= left_.read(scratch_, kEventsPerRead, std::numeric_limits<TimeNs>::max());
      drop(scratch_);
      if (!scratch_.empty()) {
        pk_->add_events(0, scratch_);
        pk_->end_left_message();
      }
      more = more || !left_.ended;
    }
    const TimeNs until = left_.ended ? std::numeric_limits<TimeNs>::max() : left_.last_t;
    if (!right_.ended) {
      scratch_.clear();
      right_.read(scratch_, left_.ended ? kEventsPerRead : std::numeric_limits<std::size_t>::max(),
                  until);
      drop(scratch_);
      if (!scratch_.empty()) pk_->add_events(1, scratch_);
      more = more || !right_.ended;
    }
    more |= read_samples(imu_, imu_t_, until, [this](std::string_view line, const LineReader& r) {
      pk_->add_imu(parse_imu(line, r));
      return true;
    });
    more |= read_samples(gt_, gt_t_, until, [this](std::string_view line, const LineReader& r) {
      pk_->add_pose(parse_pose(line, r));
      return true;
    });
    return more;
  }

  /// Drops (and counts) events outside the sensor when its size is known.
  void drop(EventArray& events) {
    if (!opt_.drop_out_of_bounds) return;
    pk_->count_out_of_bounds(drop_out_of_bounds(events, 0, static_cast<std::uint32_t>(info_.width),
                                                static_cast<std::uint32_t>(info_.height)));
  }

  template <class F>
  bool read_samples(std::unique_ptr<LineReader>& r, TimeNs& last, TimeNs until, F&& add) {
    if (!r) return false;
    std::string_view line;
    std::size_t n = 0;
    while (last <= until && n < kEventsPerRead) {
      if (!r->next(line)) {
        r.reset();
        return false;
      }
      Fields f(line, *r);
      last = f.time();
      add(line, *r);
      ++n;
    }
    return true;
  }

  SourceOptions opt_;
  EventFile left_, right_;
  std::unique_ptr<LineReader> imu_, gt_;
  TimeNs imu_t_ = std::numeric_limits<TimeNs>::min(), gt_t_ = std::numeric_limits<TimeNs>::min();
  EventArray scratch_;
};

}  // namespace

std::unique_ptr<EventSource> open_ecd(const std::string& path, const SourceOptions& options) {
  return std::make_unique<EcdSource>(path, options);
}

InputSummary inspect_ecd(const std::string& path) {
  const Layout l = find_layout(path);
  InputSummary sum;
  sum.path = path;
  sum.format = "ecd";
  bool any = false;
  auto span = [&](TimeNs a, TimeNs b) {
    if (!any) {
      sum.t_begin_ns = a;
      sum.t_end_ns = b;
      any = true;
    }
    sum.t_begin_ns = std::min(sum.t_begin_ns, a);
    sum.t_end_ns = std::max(sum.t_end_ns, b);
  };
  for (const fs::path& p : {l.left, l.right}) {
    if (p.empty()) continue;
    sum.file_bytes += fs::file_size(p);
    TopicSummary ts;
    ts.name = p.string();
    ts.type = "ecd/events.txt";
    ts.decoded = ts.is_events = true;
    EventFile f;
    f.reader = std::make_unique<LineReader>(p);
    EventArray ev;
    while (!f.ended) {
      ev.clear();
      f.read(ev, kEventsPerRead, std::numeric_limits<TimeNs>::max());
      tally_events(ev, ts, /*infer_size=*/true);
    }
    ts.out_of_bounds = f.out_of_bounds;
    ts.messages = ts.events;
    const TimeNs max_t = ts.t_event_last_ns;
    ts.t_first_ns = ts.t_event_first_ns;
    ts.t_last_ns = ts.t_event_last_ns;
    if (ts.events > 1 && max_t > ts.t_event_first_ns) {
      ts.rate_hz = static_cast<double>(ts.events - 1) / to_seconds(max_t - ts.t_event_first_ns);
    }
    if (ts.events > 0) span(ts.t_event_first_ns, max_t);
    sum.messages += ts.messages;
    sum.topics.push_back(ts);
  }
  for (const auto& [p, type] :
       {std::pair{l.imu, "ecd/imu.txt"}, std::pair{l.gt, "ecd/groundtruth.txt"}}) {
    if (p.empty()) continue;
    sum.file_bytes += fs::file_size(p);
    TopicSummary ts;
    ts.name = p.string();
    ts.type = type;
    ts.decoded = true;
    LineReader r(p);
    std::string_view line;
    while (r.next(line)) {
      Fields f(line, r);
      const TimeNs t = f.time();
      if (ts.messages == 0) ts.t_first_ns = t;
      ts.t_last_ns = t;
      ++ts.messages;
    }
    ts.t_event_first_ns = ts.t_first_ns;
    ts.t_event_last_ns = ts.t_last_ns;
    if (ts.messages > 1 && ts.t_last_ns > ts.t_first_ns) {
      ts.rate_hz = static_cast<double>(ts.messages - 1) / to_seconds(ts.t_last_ns - ts.t_first_ns);
    }
    if (ts.messages > 0) span(ts.t_first_ns, ts.t_last_ns);
    sum.messages += ts.messages;
    sum.topics.push_back(ts);
  }
  return sum;
}

}  // namespace aquaev::io::detail

namespace aquaev::io {

PinholeRadtan read_ecd_calibration(const std::string& path, int width, int height) {
  detail::LineReader r{std::filesystem::path(path)};
  std::string_view line;
  if (!r.next(line)) throw InputError(fmt::format("{}: empty calibration file", path));
  detail::Fields f(line, r);
  double v[9];
  for (double& x : v) x = f.number();
  if (v[0] <= 0 || v[1] <= 0)
    throw InputError(fmt::format("{}: focal lengths must be positive", r.where()));
  return PinholeRadtan(width, height, v[0], v[1], v[2], v[3], {v[4], v[5], v[6], v[7], v[8]});
}

}  // namespace aquaev::io
