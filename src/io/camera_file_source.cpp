/// Event-camera files (Prophesee RAW, AEDAT 4.0) as one EventSource: the left file, optionally
/// a right file (input.right_file, its times shifted by input.right_time_offset_ns) and an IMU
/// from the left file or a CSV (input.imu_file), fed to one Packetizer so two files behave like
/// one stereo recording. Each read_more() decodes one block of the left file, then the right file
/// and the CSV up to the left's latest time (bounded per call, so a stalled or misaligned file
/// cannot make memory grow: its late events are dropped and counted by the packetizer).

#include <algorithm>
#include <filesystem>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"

#include "camera_file.hpp"
#include "imu_csv.hpp"
#include "sources.hpp"

namespace aquaev::io::detail {

namespace {

constexpr int kMaxRightBlocksPerRead = 16;
constexpr std::size_t kMaxImuPerRead = 16384;
constexpr TimeNs kStartMismatchNs = kNsPerSecond;  // a larger start difference is pointed out

std::unique_ptr<CameraFile> open_file(const std::string& path, const std::string& format,
                                      const CameraFileOptions& o) {
  if (format == "raw") return open_raw_file(path, o);
  if (format == "aedat4") return open_aedat4_file(path, o);
  throw InputError(fmt::format(
      "{}: input.right_file must be a Prophesee RAW or AEDAT4 file (this is '{}')", path, format));
}

std::string describe(const CameraFileInfo& i) {
  std::string size = i.width > 0 ? fmt::format("{}x{} from {}", i.width, i.height, i.size_source)
                                 : std::string("size unknown");
  return fmt::format("{} ({}, {})", i.events_name, i.encoding, size);
}

class CameraFileSource final : public PacketizedSource {
 public:
  CameraFileSource(const std::string& path, const std::string& format, const SourceOptions& opt)
      : opt_(opt) {
    const SourceOptions defaults;
    CameraFileOptions lo;
    lo.drop_out_of_bounds = opt.drop_out_of_bounds;
    lo.events_stream = opt.left_topic;
    lo.default_events_name = defaults.left_topic;
    lo.want_imu = opt.imu_file.empty();
    lo.imu_stream = opt.imu_topic;
    lo.default_imu_name = defaults.imu_topic;
    left_ = open_file(path, format, lo);

    std::vector<std::string> notes;
    if (!left_->info().note.empty()) notes.push_back(left_->info().note);
    if (!opt.right_file.empty()) {
      std::filesystem::path rp(opt.right_file);
      if (rp.is_relative() && !std::filesystem::exists(rp))
        rp = std::filesystem::path(path).parent_path() / rp;
      CameraFileOptions ro;
      ro.drop_out_of_bounds = opt.drop_out_of_bounds;
      ro.events_stream = opt.right_topic;
      ro.default_events_name = defaults.right_topic;
      right_ = open_file(rp.string(), detect_format(rp.string()), ro);
      right_name_ = rp.string();
    } else if (format == "aedat4" && !opt.right_topic.empty() &&
               opt.right_topic != defaults.right_topic) {
      CameraFileOptions ro;  // a second event stream of the same file
      ro.drop_out_of_bounds = opt.drop_out_of_bounds;
      ro.events_stream = opt.right_topic;
      right_ = open_file(path, format, ro);
      right_name_ = path;
    }
    if (!opt.imu_file.empty()) imu_csv_ = std::make_unique<ImuCsvReader>(opt.imu_file);

    const CameraFileInfo& li = left_->info();
    info_.format = li.format;
    info_.width = li.width;
    info_.height = li.height;
    info_.left_name = path + (li.format == "aedat4" ? " stream " + li.events_name : "");
    info_.has_right = right_ != nullptr;
    info_.has_imu = imu_csv_ != nullptr || !li.imu_name.empty();
    info_.has_ground_truth = false;
    if (right_) {
      const CameraFileInfo& ri = right_->info();
      info_.right_name = right_name_ + (ri.format == "aedat4" ? " stream " + ri.events_name : "");
      if (!ri.note.empty()) notes.push_back("right: " + ri.note);
      if (ri.width != li.width || ri.height != li.height) {
        notes.push_back(fmt::format("the right camera is {}x{}, the left {}x{}", ri.width,
                                    ri.height, li.width, li.height));
      }
      if (li.begin_known && ri.begin_known) {
        const TimeNs d = ri.t_begin_ns + opt.right_time_offset_ns - li.t_begin_ns;
        if (d > kStartMismatchNs || d < -kStartMismatchNs) {
          notes.push_back(fmt::format(
              "the right file starts {:.3f} s {} the left one (input.right_time_offset_ns "
              "shifts it)",
              std::abs(to_seconds(d)), d > 0 ? "after" : "before"));
        }
      }
    }
    info_.imu_name = imu_csv_              ? opt.imu_file
                     : li.imu_name.empty() ? ""
                                           : path + " stream " + li.imu_name;
    info_.t_begin_ns = li.t_begin_ns;
    info_.t_end_ns = li.end_known ? li.t_end_ns : 0;
    if (right_ && right_->info().begin_known) {
      info_.t_begin_ns =
          std::min(info_.t_begin_ns, right_->info().t_begin_ns + opt.right_time_offset_ns);
    }
    info_.summary = fmt::format(
        "{} {}: left {}, {}, IMU {}, ground truth none{}", li.format, path, describe(li),
        right_ ? fmt::format("right {}{}", describe(right_->info()),
                             opt.right_time_offset_ns != 0
                                 ? fmt::format(" shifted by {} ns", opt.right_time_offset_ns)
                                 : "")
               : std::string("monocular"),
        info_.has_imu ? info_.imu_name : "none",
        li.end_known ? "" : "; end time unknown until read");
    for (const auto& n : notes) info_.summary += "; " + n;
    pk_ = std::make_unique<Packetizer>(opt_, info_.has_right, info_.has_imu);
  }

  [[nodiscard]] SourceStats stats() const override {
    SourceStats s = pk_->stats();
    for (const CameraFile* f : {left_.get(), right_.get()}) {
      if (f == nullptr) continue;
      const CameraFileCounts& c = f->counts();
      s.dropped_out_of_bounds += c.events.out_of_bounds;
      s.triggers += c.events.triggers;
      s.skipped_words += c.events.before_time + c.events.unknown_words + c.bad_times;
      s.skipped_bytes += c.truncated_bytes;
    }
    return s;
  }

 private:
  bool read_more() override {
    bool more = false;
    if (!left_done_) {
      events_.clear();
      imu_.clear();
      if (left_->read(events_, imu_)) {
        more = true;
        pk_->count_message();
        if (events_.empty() && imu_.empty()) pk_->count_empty_message();
        for (const Event& e : events_) left_latest_ = std::max(left_latest_, e.t_ns);
        pk_->add_events(0, events_);
        pk_->end_left_message();
        for (const ImuSample& s : imu_) {
          left_latest_ = std::max(left_latest_, s.t_ns);
          pk_->add_imu(s);
        }
      } else {
        left_done_ = true;
      }
    }
    const TimeNs until = left_done_ ? std::numeric_limits<TimeNs>::max() : left_latest_;
    if (right_ && !right_done_) {
      for (int k = 0; k < kMaxRightBlocksPerRead && !right_done_ && right_latest_ <= until; ++k) {
        events_.clear();
        imu_.clear();
        if (!right_->read(events_, imu_)) {
          right_done_ = true;
          break;
        }
        pk_->count_message();
        for (Event& e : events_) {
          e.t_ns += opt_.right_time_offset_ns;
          right_latest_ = std::max(right_latest_, e.t_ns);
        }
        pk_->add_events(1, events_);
      }
      more = more || !right_done_;
    }
    if (imu_csv_ && !imu_done_) {
      ImuSample s;
      for (std::size_t k = 0; k < kMaxImuPerRead && imu_latest_ <= until; ++k) {
        if (!imu_csv_->next(s)) {
          imu_done_ = true;
          break;
        }
        imu_latest_ = s.t_ns;
        pk_->add_imu(s);
      }
      more = more || !imu_done_;
    }
    return more;
  }

  SourceOptions opt_;
  std::unique_ptr<CameraFile> left_, right_;
  std::string right_name_;
  std::unique_ptr<ImuCsvReader> imu_csv_;
  bool left_done_ = false, right_done_ = false, imu_done_ = false;
  TimeNs left_latest_ = std::numeric_limits<TimeNs>::min();
  TimeNs right_latest_ = std::numeric_limits<TimeNs>::min();
  TimeNs imu_latest_ = std::numeric_limits<TimeNs>::min();
  EventArray events_;
  std::vector<ImuSample> imu_;
};

}  // namespace

std::unique_ptr<EventSource> open_camera_files(const std::string& path, const std::string& format,
                                               const SourceOptions& options) {
  return std::make_unique<CameraFileSource>(path, format, options);
}

InputSummary inspect_raw(const std::string& path) {
  CameraFileOptions o;
  o.drop_out_of_bounds = true;
  auto f = open_raw_file(path, o);
  const CameraFileInfo& info = f->info();
  InputSummary sum;
  sum.path = path;
  sum.format = "raw";
  sum.file_bytes = std::filesystem::file_size(path);
  TopicSummary ts;
  ts.name = path;
  ts.type = "prophesee/raw";
  ts.encoding = info.encoding;
  ts.decoded = ts.is_events = true;
  ts.width = info.width;
  ts.height = info.height;
  EventArray ev;
  std::vector<ImuSample> imu;
  while (true) {
    ev.clear();
    if (!f->read(ev, imu)) break;
    tally_events(ev, ts, /*infer_size=*/info.width == 0);
  }
  const CameraFileCounts& c = f->counts();
  ts.out_of_bounds = c.events.out_of_bounds;
  ts.triggers = c.events.triggers;
  ts.messages = ts.events;  // as for text files: one "message" per event (rate = event rate)
  ts.t_first_ns = ts.t_event_first_ns;
  ts.t_last_ns = ts.t_event_last_ns;
  if (ts.events > 1 && ts.t_last_ns > ts.t_first_ns) {
    ts.rate_hz = static_cast<double>(ts.events - 1) / to_seconds(ts.t_last_ns - ts.t_first_ns);
  }
  sum.t_begin_ns = ts.t_first_ns;
  sum.t_end_ns = ts.t_last_ns;
  sum.messages = ts.messages;
  sum.topics.push_back(ts);
  if (!info.note.empty()) sum.notes.push_back(info.note);
  if (c.events.before_time > 0)
    sum.notes.push_back(fmt::format("{} events before the first full time stamp (not counted)",
                                    c.events.before_time));
  if (c.events.unknown_words > 0)
    sum.notes.push_back(
        fmt::format("{} words of an unknown type (skipped)", c.events.unknown_words));
  if (c.truncated_bytes > 0)
    sum.notes.push_back(
        fmt::format("the file ends inside a word: {} bytes not decoded", c.truncated_bytes));
  if (info.width == 0)
    sum.notes.push_back("the header states no sensor size: the events' extent is shown");
  return sum;
}

}  // namespace aquaev::io::detail
