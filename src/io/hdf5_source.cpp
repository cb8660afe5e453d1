/// HDF5 event files through the HDF5 C API, read in hyperslabs (memory does not grow with the
/// file). Layouts:
///  - DSEC: events/{x,y,t,p} (t: microseconds after the scalar t_offset [us]), ms_to_idx;
///    Blosc-compressed datasets decode through Debian's hdf5-filter-plugin-blosc-serial (HDF5
///    finds it in its default plugin folder);
///  - TUM-VIE: events/{x,y,t,p} with t in microseconds, no t_offset;
///  - MVSEC: davis/{left,right}/events, an N x 4 float64 array of x, y, t [s], p (-1/+1);
///    IMU davis/left/imu (N x 6: ax ay az [m/s^2], wx wy wz [rad/s]) with davis/left/imu_ts [s];
///    ground truth davis/left/pose or davis/left/odometry (N x 4 x 4 T_w_c of the left DAVIS)
///    with <name>_ts [s], in the file itself or in its sibling X_gt.hdf5 beside X_data.hdf5.
/// Stereo: MVSEC holds both cameras in one file; for DSEC/TUM-VIE (one file per camera) set
/// right_topic to the right camera's file (absolute or relative to the left file's folder).
/// info(): the time span is the first and last event of each camera; the sensor size comes from
/// what the files state: MVSEC's davis/left/image_raw (N x H x W), DSEC's rectify_map.h5 beside
/// the events file (H x W x 2); otherwise it is unknown (0) and `aquaev inspect` measures the
/// events' extent.

#include <filesystem>
#include <limits>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <hdf5.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/packetizer.hpp"

#include "sources.hpp"

namespace aquaev::io::detail {

namespace fs = std::filesystem;

namespace {

constexpr hsize_t kEventsPerRead = 1 << 16;  // rows per hyperslab read (1 MB of events)

/// Owns one HDF5 identifier.
class Id {
 public:
  Id() = default;
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() { reset(); }
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  [[nodiscard]] hid_t get() const { return id_; }
  [[nodiscard]] bool valid() const { return id_ >= 0; }

 private:
  void reset() {
    if (id_ >= 0 && close_ != nullptr) close_(id_);
    id_ = -1;
  }
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

bool exists(hid_t file, const std::string& path) {
  // Walk the path one link at a time (H5Lexists fails on a missing intermediate group).
  std::string sofar;
  std::size_t start = 0;
  while (start < path.size()) {
    const std::size_t slash = path.find('/', start);
    if (!sofar.empty()) sofar.push_back('/');
    sofar.append(path, start, slash == std::string::npos ? std::string::npos : slash - start);
    htri_t r = -1;
    H5E_BEGIN_TRY { r = H5Lexists(file, sofar.c_str(), H5P_DEFAULT); }
    H5E_END_TRY;
    if (r <= 0) return false;
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return true;
}

Id open_file(const std::string& path) {
  hid_t f = -1;
  H5E_BEGIN_TRY { f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT); }
  H5E_END_TRY;
  if (f < 0) throw InputError(fmt::format("{}: not a readable HDF5 file", path));
  return {f, H5Fclose};
}

/// One dataset with its dimensions.
struct Dataset {
  Id id;
  std::vector<hsize_t> dims;
};

Dataset open_dataset(hid_t file, const std::string& name, const std::string& path) {
  Dataset d;
  hid_t id = -1;
  H5E_BEGIN_TRY { id = H5Dopen2(file, name.c_str(), H5P_DEFAULT); }
  H5E_END_TRY;
  if (id < 0) throw InputError(fmt::format("{}: cannot open dataset {}", path, name));
  d.id = Id(id, H5Dclose);
  Id space(H5Dget_space(id), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw InputError(fmt::format("{}: dataset {} has no shape", path, name));
  d.dims.resize(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), d.dims.data(), nullptr);
  return d;
}

/// Reads rows [first, first + count) of a 1-D or 2-D dataset converted to `mem_type`.
void read_rows(const Dataset& d, hsize_t first, hsize_t count, hid_t mem_type, void* out,
               const std::string& what) {
  Id space(H5Dget_space(d.id.get()), H5Sclose);
  std::vector<hsize_t> start(d.dims.size(), 0), cnt = d.dims;
  start[0] = first;
  cnt[0] = count;
  Id mem(H5Screate_simple(static_cast<int>(cnt.size()), cnt.data(), nullptr), H5Sclose);
  herr_t r = -1;
  H5E_BEGIN_TRY {
    r = H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, cnt.data(),
                            nullptr);
    if (r >= 0) r = H5Dread(d.id.get(), mem_type, mem.get(), space.get(), H5P_DEFAULT, out);
  }
  H5E_END_TRY;
  if (r < 0) {
    throw InputError(fmt::format(
        "{}: cannot read rows {}..{} (a compression filter such as Blosc may be missing: install "
        "hdf5-filter-plugin-blosc-serial)",
        what, first, first + count));
  }
}

/// The events of one camera in an HDF5 file.
class EventStream {
 public:
  EventStream(const std::string& path, const std::string& group_or_empty) : path_(path) {
    file_ = open_file(path);
    const hid_t f = file_.get();
    if (group_or_empty.empty() && exists(f, "events/x")) {
      columns_ = true;
      x_ = open_dataset(f, "events/x", path);
      y_ = open_dataset(f, "events/y", path);
      t_ = open_dataset(f, "events/t", path);
      p_ = open_dataset(f, "events/p", path);
      n_ = x_.dims.empty() ? 0 : x_.dims[0];
      for (const Dataset* d : {&y_, &t_, &p_}) {
        if (d->dims.size() != 1 || d->dims[0] != n_) {
          throw InputError(fmt::format("{}: events/x, y, t, p differ in length", path));
        }
      }
      if (exists(f, "t_offset")) {
        const Dataset off = open_dataset(f, "t_offset", path);
        std::int64_t v = 0;
        herr_t r = -1;
        H5E_BEGIN_TRY {
          r = H5Dread(off.id.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v);
        }
        H5E_END_TRY;
        if (r < 0) throw InputError(fmt::format("{}: cannot read t_offset", path));
        t_offset_us_ = v;
        layout_ = "dsec";
      } else {
        layout_ = "tum-vie";
      }
      name_ = path + ":events";
    } else {
      const std::string g = group_or_empty.empty() ? "davis/left/events" : group_or_empty;
      if (!exists(f, g)) {
        throw InputError(
            fmt::format("{}: no events/x (DSEC, TUM-VIE) nor {} (MVSEC) dataset", path, g));
      }
      columns_ = false;
      x_ = open_dataset(f, g, path);
      if (x_.dims.size() != 2 || x_.dims[1] < 4) {
        throw InputError(fmt::format("{}: {} is not an N x 4 array (x, y, t, p)", path, g));
      }
      n_ = x_.dims[0];
      layout_ = "mvsec";
      name_ = path + ":" + g;
    }
  }

  /// Appends up to max events; returns false when none are left.
  bool read(EventArray& out, hsize_t max) {
    if (pos_ >= n_) return false;
    const hsize_t n = std::min(max, n_ - pos_);
    const std::size_t base = out.size();
    out.resize(base + n);
    Event* e = out.data() + base;
    if (columns_) {
      xs_.resize(n);
      ys_.resize(n);
      ts_.resize(n);
      ps_.resize(n);
      read_rows(x_, pos_, n, H5T_NATIVE_UINT16, xs_.data(), name_ + "/x");
      read_rows(y_, pos_, n, H5T_NATIVE_UINT16, ys_.data(), name_ + "/y");
      read_rows(t_, pos_, n, H5T_NATIVE_INT64, ts_.data(), name_ + "/t");
      read_rows(p_, pos_, n, H5T_NATIVE_INT8, ps_.data(), name_ + "/p");
      for (hsize_t i = 0; i < n; ++i) {
        e[i] = Event{(t_offset_us_ + ts_[i]) * kNsPerUs, xs_[i], ys_[i], ps_[i] > 0};
      }
    } else {
      rows_.resize(n * x_.dims[1]);
      read_rows(x_, pos_, n, H5T_NATIVE_DOUBLE, rows_.data(), name_);
      const hsize_t w = x_.dims[1];
      for (hsize_t i = 0; i < n; ++i) {
        const double* r = rows_.data() + i * w;
        const double x = r[0], y = r[1];
        const bool ok = x >= 0 && y >= 0 && x < 65536 && y < 65536;
        e[i] = Event{from_seconds(r[2]), static_cast<std::uint16_t>(ok ? x : 65535),
                     static_cast<std::uint16_t>(ok ? y : 65535), r[3] > 0};
      }
    }
    pos_ += n;
    return true;
  }
  [[nodiscard]] hsize_t size() const { return n_; }
  /// The time of event i (one row read).
  [[nodiscard]] TimeNs time_of(hsize_t i) const {
    if (columns_) {
      std::int64_t t = 0;
      read_rows(t_, i, 1, H5T_NATIVE_INT64, &t, name_ + "/t");
      return (t_offset_us_ + t) * kNsPerUs;
    }
    std::vector<double> row(x_.dims[1]);
    read_rows(x_, i, 1, H5T_NATIVE_DOUBLE, row.data(), name_);
    return from_seconds(row[2]);
  }
  [[nodiscard]] const std::string& layout() const { return layout_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] bool done() const { return pos_ >= n_; }

 private:
  std::string path_, layout_, name_;
  Id file_;
  bool columns_ = true;
  Dataset x_, y_, t_, p_;
  hsize_t n_ = 0, pos_ = 0;
  std::int64_t t_offset_us_ = 0;
  std::vector<std::uint16_t> xs_, ys_;
  std::vector<std::int64_t> ts_;
  std::vector<std::int8_t> ps_;
  std::vector<double> rows_;
};

/// Rows of an N x ... float64 dataset with an N-vector of times [s] (MVSEC's <name> and
/// <name>_ts), read in blocks.
class SampleStream {
 public:
  SampleStream(const std::string& path, const std::string& name) : name_(path + ":" + name) {
    file_ = open_file(path);
    data_ = open_dataset(file_.get(), name, path);
    ts_ = open_dataset(file_.get(), name + "_ts", path);
    n_ = data_.dims.empty() ? 0 : data_.dims[0];
    cols_ = 1;
    for (std::size_t i = 1; i < data_.dims.size(); ++i) cols_ *= data_.dims[i];
    if (ts_.dims.size() != 1 || ts_.dims[0] != n_) {
      throw InputError(fmt::format("{}: {} and {}_ts differ in length", path, name, name));
    }
  }
  /// Calls add(t_ns, row) for the samples up to `until` (at most one block); false when none
  /// are left.
  template <class F>
  bool feed(TimeNs until, F&& add) {
    for (std::size_t k = 0; k < kEventsPerRead; ++k) {
      if (at_ == rows_.size() / std::max<hsize_t>(cols_, 1)) {
        if (pos_ >= n_) return false;
        const hsize_t n = std::min<hsize_t>(kEventsPerRead, n_ - pos_);
        rows_.resize(n * cols_);
        times_.resize(n);
        read_rows(data_, pos_, n, H5T_NATIVE_DOUBLE, rows_.data(), name_);
        read_rows(ts_, pos_, n, H5T_NATIVE_DOUBLE, times_.data(), name_ + "_ts");
        pos_ += n;
        at_ = 0;
      }
      const TimeNs t = from_seconds(times_[at_]);
      if (t > until) return true;
      add(t, rows_.data() + at_ * cols_);
      ++at_;
    }
    return true;
  }
  [[nodiscard]] hsize_t size() const { return n_; }
  [[nodiscard]] hsize_t columns() const { return cols_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  /// The times of the first and last sample (n > 0).
  [[nodiscard]] std::pair<TimeNs, TimeNs> span() const {
    double a = 0, b = 0;
    read_rows(ts_, 0, 1, H5T_NATIVE_DOUBLE, &a, name_ + "_ts");
    read_rows(ts_, n_ - 1, 1, H5T_NATIVE_DOUBLE, &b, name_ + "_ts");
    return {from_seconds(a), from_seconds(b)};
  }

 private:
  std::string name_;
  Id file_;
  Dataset data_, ts_;
  hsize_t n_ = 0, cols_ = 1, pos_ = 0;
  std::size_t at_ = 0;
  std::vector<double> rows_, times_;
};

ImuSample imu_from_row(TimeNs t, const double* r) {
  return ImuSample{t, Eigen::Vector3d(r[0], r[1], r[2]), Eigen::Vector3d(r[3], r[4], r[5])};
}

/// A 4 x 4 row-major T_w_c as a pose.
PoseStamped pose_from_row(TimeNs t, const double* r) {
  Eigen::Matrix3d R;
  R << r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10];
  PoseStamped p;
  p.t_ns = t;
  p.p_w_b = Eigen::Vector3d(r[3], r[7], r[11]);
  p.q_w_b = Eigen::Quaterniond(R).normalized();
  return p;
}

/// `name` (a leading '/' ignored) as a dataset of `path` with a name_ts sibling, else "".
std::string sample_dataset(const std::string& path, std::string name) {
  if (!name.empty() && name.front() == '/') name.erase(0, 1);
  if (name.empty()) return "";
  Id f = open_file(path);
  return exists(f.get(), name) && exists(f.get(), name + "_ts") ? name : "";
}

/// MVSEC IMU per the options: imu_topic if it names a dataset, else davis/left/imu; nullptr
/// when imu_topic is "" or the file has none.
std::unique_ptr<SampleStream> open_mvsec_imu(const std::string& path, const SourceOptions& o) {
  if (o.imu_topic.empty()) return nullptr;
  std::string name = sample_dataset(path, o.imu_topic);
  if (name.empty()) name = sample_dataset(path, "davis/left/imu");
  if (name.empty()) return nullptr;
  auto s = std::make_unique<SampleStream>(path, name);
  if (s->columns() < 6)
    throw InputError(fmt::format("{}: {} has {} columns, not 6", path, name, s->columns()));
  return s;
}

/// MVSEC ground truth per the options ("" = davis/left/pose, else davis/left/odometry; "none" =
/// off), looked up in the file and then in its sibling X_gt.hdf5 (for X_data.hdf5).
std::unique_ptr<SampleStream> open_mvsec_gt(const std::string& path, const SourceOptions& o) {
  if (o.gt_topic == "none") return nullptr;
  std::vector<std::string> files = {path};
  for (const char* ext : {".hdf5", ".h5"}) {
    const std::string data = std::string("_data") + ext;
    if (path.size() > data.size() &&
        path.compare(path.size() - data.size(), data.size(), data) == 0) {
      const std::string gt = path.substr(0, path.size() - data.size()) + "_gt" + ext;
      if (fs::is_regular_file(gt)) files.push_back(gt);
    }
  }
  const std::vector<std::string> names =
      o.gt_topic.empty() ? std::vector<std::string>{"davis/left/pose", "davis/left/odometry"}
                         : std::vector<std::string>{o.gt_topic};
  for (const auto& name : names) {
    for (const auto& f : files) {
      const std::string found = sample_dataset(f, name);
      if (found.empty()) continue;
      auto s = std::make_unique<SampleStream>(f, found);
      if (s->columns() != 16)
        throw InputError(fmt::format("{}: {} is not an N x 4 x 4 array of poses", f, found));
      return s;
    }
  }
  if (!o.gt_topic.empty())
    throw InputError(
        fmt::format("{}: no ground-truth dataset '{}' (with {}_ts)", path, o.gt_topic, o.gt_topic));
  return nullptr;
}

/// The sensor size the files state (0, 0 when they do not): MVSEC davis/left/image_raw
/// (N x H x W); DSEC rectify_map.h5 beside the events file (H x W x 2).
std::pair<int, int> stated_sensor_size(const std::string& path, const std::string& layout) {
  auto dims_of = [](const std::string& file, const std::string& name) -> std::vector<hsize_t> {
    Id f = open_file(file);
    if (!exists(f.get(), name)) return {};
    return open_dataset(f.get(), name, file).dims;
  };
  if (layout == "mvsec") {
    const auto d = dims_of(path, "davis/left/image_raw");
    if (d.size() == 3) return {static_cast<int>(d[2]), static_cast<int>(d[1])};
  } else {
    const fs::path map = fs::path(path).parent_path() / "rectify_map.h5";
    if (fs::is_regular_file(map)) {
      const auto d = dims_of(map.string(), "rectify_map");
      if (d.size() == 3 && d[2] == 2) return {static_cast<int>(d[1]), static_cast<int>(d[0])};
    }
  }
  return {0, 0};
}

/// The right camera of `path` per the options: another file (DSEC/TUM-VIE) or davis/right/events.
std::unique_ptr<EventStream> open_right(const std::string& path, const EventStream& left,
                                        const SourceOptions& o) {
  if (o.right_topic.empty()) return nullptr;
  if (left.layout() == "mvsec") {
    Id f = open_file(path);
    if (!exists(f.get(), "davis/right/events")) return nullptr;
    return std::make_unique<EventStream>(path, "davis/right/events");
  }
  fs::path r(o.right_topic);
  if (r.is_relative()) r = fs::path(path).parent_path() / r;
  if (!fs::is_regular_file(r)) return nullptr;
  return std::make_unique<EventStream>(r.string(), "");
}

class Hdf5Source final : public PacketizedSource {
 public:
  Hdf5Source(const std::string& path, const SourceOptions& options)
      : opt_(options), left_(path, "") {
    right_ = open_right(path, left_, options);
    if (left_.layout() == "mvsec") {
      imu_ = open_mvsec_imu(path, options);
      gt_ = open_mvsec_gt(path, options);
    }
    info_.format = "hdf5";
    info_.left_name = left_.name();
    info_.right_name = right_ ? right_->name() : "";
    info_.imu_name = imu_ ? imu_->name() : "";
    info_.gt_name = gt_ ? gt_->name() : "";
    info_.has_right = right_ != nullptr;
    info_.has_imu = imu_ != nullptr;
    info_.has_ground_truth = gt_ != nullptr;
    std::tie(info_.width, info_.height) = stated_sensor_size(path, left_.layout());
    for (const EventStream* e : {&left_, right_.get()}) {
      if (e == nullptr || e->size() == 0) continue;
      const TimeNs a = e->time_of(0), b = e->time_of(e->size() - 1);
      const bool first = info_.t_begin_ns == 0 && info_.t_end_ns == 0;
      info_.t_begin_ns = first ? a : std::min(info_.t_begin_ns, a);
      info_.t_end_ns = first ? b : std::max(info_.t_end_ns, b);
    }
    info_.summary = fmt::format(
        "hdf5 ({}) {}: left {} ({} events), {}, IMU {}, ground truth {}, sensor {}", left_.layout(),
        path, left_.name(), left_.size(), right_ ? "right " + right_->name() : "monocular",
        imu_ ? imu_->name() : "none", gt_ ? gt_->name() : "none",
        info_.width > 0 ? fmt::format("{}x{}", info_.width, info_.height)
                        : std::string("size unknown (not stated in the file)"));
    if (!opt_.right_topic.empty() && !right_) {
      info_.summary += fmt::format("; right '{}' not found", opt_.right_topic);
    }
    pk_ = std::make_unique<Packetizer>(opt_, info_.has_right, info_.has_imu);
  }

 private:
  bool read_more() override {
    bool more = false;
    scratch_.clear();
    if (left_.read(scratch_, kEventsPerRead)) {
      pk_->count_message();
      pk_->add_events(0, scratch_);
      pk_->end_left_message();
      more = true;
    }
    if (right_) {
      // keep the right camera level with the left one
      const TimeNs until =
          scratch_.empty() ? std::numeric_limits<TimeNs>::max() : scratch_.back().t_ns;
      while (!right_->done()) {
        right_scratch_.clear();
        right_->read(right_scratch_, kEventsPerRead);
        pk_->add_events(1, right_scratch_);
        more = true;
        if (scratch_.empty()) break;  // left is done: one block per call
        if (!right_scratch_.empty() && right_scratch_.back().t_ns >= until) break;
      }
    }
    // IMU and ground truth level with the left camera (a block at a time once it has ended).
    const TimeNs until =
        scratch_.empty() ? std::numeric_limits<TimeNs>::max() : scratch_.back().t_ns;
    if (imu_) {
      more |= imu_->feed(until,
                         [this](TimeNs t, const double* r) { pk_->add_imu(imu_from_row(t, r)); });
    }
    if (gt_) {
      more |= gt_->feed(until,
                        [this](TimeNs t, const double* r) { pk_->add_pose(pose_from_row(t, r)); });
    }
    return more;
  }

  SourceOptions opt_;
  EventStream left_;
  std::unique_ptr<EventStream> right_;
  std::unique_ptr<SampleStream> imu_, gt_;
  EventArray scratch_, right_scratch_;
};

}  // namespace

std::unique_ptr<EventSource> open_hdf5(const std::string& path, const SourceOptions& options) {
  return std::make_unique<Hdf5Source>(path, options);
}

InputSummary inspect_hdf5(const std::string& path) {
  InputSummary sum;
  sum.path = path;
  sum.format = "hdf5";
  sum.file_bytes = fs::file_size(path);
  std::vector<std::unique_ptr<EventStream>> streams;
  streams.push_back(std::make_unique<EventStream>(path, ""));
  if (streams[0]->layout() == "mvsec") {
    Id f = open_file(path);
    if (exists(f.get(), "davis/right/events")) {
      streams.push_back(std::make_unique<EventStream>(path, "davis/right/events"));
    }
  }
  bool any = false;
  for (auto& s : streams) {
    TopicSummary ts;
    ts.name = s->name();
    ts.type = s->layout() + "/events";
    ts.decoded = ts.is_events = true;
    EventArray ev;
    while (true) {
      ev.clear();
      if (!s->read(ev, kEventsPerRead)) break;
      ++ts.messages;
      tally_events(ev, ts, /*infer_size=*/true);
    }
    ts.t_first_ns = ts.t_event_first_ns;
    ts.t_last_ns = ts.t_event_last_ns;
    if (ts.events > 0) {
      sum.t_begin_ns = any ? std::min(sum.t_begin_ns, ts.t_first_ns) : ts.t_first_ns;
      sum.t_end_ns = any ? std::max(sum.t_end_ns, ts.t_last_ns) : ts.t_last_ns;
      any = true;
    }
    sum.messages += ts.messages;
    sum.topics.push_back(ts);
  }
  // MVSEC IMU and ground truth: counts and spans from their time vectors.
  if (streams[0]->layout() == "mvsec") {
    std::vector<std::pair<std::unique_ptr<SampleStream>, const char*>> samples;
    samples.emplace_back(open_mvsec_imu(path, SourceOptions{}), "mvsec/imu");
    SourceOptions o;
    for (const char* name : {"davis/left/pose", "davis/left/odometry"}) {
      o.gt_topic = name;
      try {
        samples.emplace_back(open_mvsec_gt(path, o), "mvsec/pose");
      } catch (const InputError&) {  // absent: not listed
      }
    }
    for (const auto& [s, type] : samples) {
      if (!s || s->size() == 0) continue;
      TopicSummary ts;
      ts.name = s->name();
      ts.type = type;
      ts.decoded = true;
      ts.messages = s->size();
      std::tie(ts.t_first_ns, ts.t_last_ns) = s->span();
      ts.t_event_first_ns = ts.t_first_ns;
      ts.t_event_last_ns = ts.t_last_ns;
      if (ts.messages > 1 && ts.t_last_ns > ts.t_first_ns)
        ts.rate_hz =
            static_cast<double>(ts.messages - 1) / to_seconds(ts.t_last_ns - ts.t_first_ns);
      sum.messages += ts.messages;
      sum.topics.push_back(ts);
    }
  }
  return sum;
}

}  // namespace aquaev::io::detail
