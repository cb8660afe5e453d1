/// HDF5 event files through the HDF5 C API, read in hyperslabs (memory does not grow with the
/// file). Layouts:
///  - DSEC: events/{x,y,t,p} (t: microseconds after the scalar t_offset [us]), ms_to_idx;
///    Blosc-compressed datasets decode through Debian's hdf5-filter-plugin-blosc-serial (HDF5
///    finds it in its default plugin folder);
///  - TUM-VIE: events/{x,y,t,p} with t in microseconds, no t_offset;
///  - MVSEC: davis/{left,right}/events, an N x 4 float64 array of x, y, t [s], p (-1/+1).
/// Stereo: MVSEC holds both cameras in one file; for DSEC/TUM-VIE (one file per camera) set
/// right_topic to the right camera's file (absolute or relative to the left file's folder).

#include <filesystem>
#include <limits>

#include <fmt/format.h>
#include <hdf5.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/packetizer.hpp"

#include "sources.hpp"

namespace aquaev::io::detail {

namespace fs = std::filesystem;

namespace {

constexpr hsize_t kEventsPerRead = 1 << 18;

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
    info_.format = "hdf5";
    info_.left_name = left_.name();
    info_.right_name = right_ ? right_->name() : "";
    info_.has_right = right_ != nullptr;
    info_.summary = fmt::format(
        "hdf5 ({}) {}: left {} ({} events), {}, IMU none, ground truth "
        "none, sensor size unknown",
        left_.layout(), path, left_.name(), left_.size(),
        right_ ? "right " + right_->name() : "monocular");
    if (!opt_.right_topic.empty() && !right_) {
      info_.summary += fmt::format("; right '{}' not found", opt_.right_topic);
    }
    pk_ = std::make_unique<Packetizer>(opt_, info_.has_right, false);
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
    return more;
  }

  SourceOptions opt_;
  EventStream left_;
  std::unique_ptr<EventStream> right_;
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
    TimeNs max_t = std::numeric_limits<TimeNs>::min();
    while (true) {
      ev.clear();
      if (!s->read(ev, kEventsPerRead)) break;
      ++ts.messages;
      for (const Event& e : ev) {
        if (ts.events == 0) ts.t_event_first_ns = e.t_ns;
        if (e.t_ns < max_t) ++ts.out_of_order;
        max_t = std::max(max_t, e.t_ns);
        ++ts.events;
        ++(e.polarity ? ts.on : ts.off);
        ts.width = std::max(ts.width, e.x + 1);
        ts.height = std::max(ts.height, e.y + 1);
      }
    }
    ts.t_event_last_ns = ts.events ? max_t : 0;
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
  return sum;
}

}  // namespace aquaev::io::detail
