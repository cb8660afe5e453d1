/// AEDAT 4.0 files as a camera file: one event stream (and optionally one IMU stream) of an
/// aedat4::Reader, packet by packet; trigger packets are counted, frames skipped.

#include <algorithm>
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/aedat4.hpp"

#include "camera_file.hpp"
#include "sources.hpp"

namespace aquaev::io::detail {

namespace {

std::string describe(const std::vector<aedat4::StreamInfo>& streams) {
  std::string s;
  for (const auto& st : streams) {
    s += fmt::format("{}{} '{}' ({})", s.empty() ? "" : ", ", st.id, st.name, st.type);
  }
  return s;
}

/// The stream `want` names (its name or its id), or nullptr.
const aedat4::StreamInfo* named(const std::vector<aedat4::StreamInfo>& streams,
                                const std::string& want) {
  for (const auto& s : streams) {
    if (s.name == want || std::to_string(s.id) == want) return &s;
  }
  return nullptr;
}

const aedat4::StreamInfo* first_of(const std::vector<aedat4::StreamInfo>& streams,
                                   const char* type) {
  for (const auto& s : streams) {
    if (s.type == type) return &s;
  }
  return nullptr;
}

class Aedat4File final : public CameraFile {
 public:
  Aedat4File(const std::string& path, const CameraFileOptions& o)
      : reader_(path), drop_(o.drop_out_of_bounds) {
    const auto& streams = reader_.streams();
    const std::string listing = describe(streams);
    // Events: a named stream, or the first EVTS stream.
    const aedat4::StreamInfo* ev = nullptr;
    if (o.events_stream.empty() || o.events_stream == o.default_events_name) {
      ev = first_of(streams, "EVTS");
      if (ev == nullptr)
        throw InputError(fmt::format("{}: no event stream; the file has: {}", path, listing));
    } else {
      ev = named(streams, o.events_stream);
      if (ev == nullptr) {
        throw InputError(fmt::format("{}: no event stream '{}'; the file has: {}", path,
                                     o.events_stream, listing));
      }
      if (ev->type != "EVTS") {
        throw InputError(fmt::format("{}: stream '{}' holds {}, not events; the file has: {}", path,
                                     o.events_stream, ev->type, listing));
      }
    }
    events_id_ = ev->id;
    std::vector<std::int32_t> selected = {ev->id};
    // IMU: "" none, the default = the first IMUS stream, else the named stream.
    if (o.want_imu && !o.imu_stream.empty()) {
      const aedat4::StreamInfo* imu = nullptr;
      if (o.imu_stream == o.default_imu_name) {
        imu = first_of(streams, "IMUS");
      } else {
        imu = named(streams, o.imu_stream);
        if (imu != nullptr && imu->type != "IMUS") {
          throw InputError(
              fmt::format("{}: stream '{}' holds {}, not IMU samples; the file has: {}", path,
                          o.imu_stream, imu->type, listing));
        }
        if (imu == nullptr)
          info_.note = fmt::format("IMU stream '{}' not in the file", o.imu_stream);
      }
      if (imu != nullptr) {
        imu_id_ = imu->id;
        selected.push_back(imu->id);
        info_.imu_name = fmt::format("{} {}", imu->id, imu->name);
      }
    }
    for (const auto& s : streams) {
      if (s.type == "TRIG") selected.push_back(s.id);  // counted
    }
    reader_.select(selected);
    std::size_t n_events = 0;
    for (const auto& s : streams) n_events += s.type == "EVTS" ? 1 : 0;
    if (n_events > 1) {
      const std::string more = fmt::format("{} event streams ({}); this one is {} '{}'", n_events,
                                           listing, ev->id, ev->name);
      info_.note = info_.note.empty() ? more : info_.note + "; " + more;
    }

    info_.format = "aedat4";
    info_.encoding = aedat4::to_string(reader_.compression());
    info_.events_name = fmt::format("{} {}", ev->id, ev->name);
    info_.width = ev->width;
    info_.height = ev->height;
    info_.size_source = ev->width > 0 ? "stream info sizeX/sizeY" : "";
    if (const auto span = reader_.table_span(ev->id)) {
      info_.t_begin_ns = span->first;
      info_.t_end_ns = span->second;
      info_.begin_known = info_.end_known = true;
    } else {
      find_first_time(path);
    }
  }

  bool read(EventArray& events, std::vector<ImuSample>& imu) override {
    for (;;) {
      if (!reader_.next(p_)) {
        counts_.truncated_bytes = reader_.truncated_bytes();
        return false;
      }
      ++counts_.blocks;
      counts_.bad_times += p_.bad_times;
      counts_.events.triggers += p_.triggers;
      counts_.frames += p_.frames;
      if (p_.stream_id == events_id_) {
        counts_.events.out_of_bounds += p_.negative_coords;
        const auto w = static_cast<std::uint32_t>(info_.width);
        const auto h = static_cast<std::uint32_t>(info_.height);
        const std::size_t from = events.size();
        if (events.empty()) {
          events.swap(p_.events);  // no copy (the caller's buffer is reused by the next packet)
        } else {
          events.insert(events.end(), p_.events.begin(), p_.events.end());
        }
        if (drop_) counts_.events.out_of_bounds += drop_out_of_bounds(events, from, w, h);
        for (std::size_t i = from; i < events.size(); ++i) {
          ++(events[i].polarity ? counts_.events.on : counts_.events.off);
        }
        return true;
      }
      if (p_.stream_id == imu_id_) {
        imu.insert(imu.end(), p_.imu.begin(), p_.imu.end());
        return true;
      }
      // trigger packets: counted above; read on
    }
  }

 private:
  void find_first_time(const std::string& path) {
    aedat4::Reader r(path);
    r.select({events_id_});
    aedat4::Packet p;
    while (r.next(p)) {
      if (p.has_time) {
        info_.t_begin_ns = p.t_first_ns;
        info_.begin_known = true;
        return;
      }
    }
  }

  aedat4::Reader reader_;
  bool drop_;
  std::int32_t events_id_ = -1, imu_id_ = -1;
  aedat4::Packet p_;
};

}  // namespace

std::unique_ptr<CameraFile> open_aedat4_file(const std::string& path, const CameraFileOptions& o) {
  return std::make_unique<Aedat4File>(path, o);
}

InputSummary inspect_aedat4(const std::string& path) {
  aedat4::Reader r(path);
  InputSummary sum;
  sum.path = path;
  sum.format = "aedat4";
  sum.file_bytes = r.file_bytes();
  std::vector<TopicSummary>& topics = sum.topics;
  for (const auto& s : r.streams()) {
    TopicSummary ts;
    ts.name = fmt::format("{} {}", s.id, s.name);
    ts.type = "aedat4/" + s.type;
    ts.decoded = s.type == "EVTS" || s.type == "IMUS" || s.type == "TRIG" || s.type == "FRME";
    ts.is_events = s.type == "EVTS";
    ts.width = s.width;
    ts.height = s.height;
    ts.encoding = ts.is_events ? aedat4::to_string(r.compression()) : "";
    topics.push_back(ts);
  }
  auto index_of = [&](std::int32_t id) {
    for (std::size_t i = 0; i < r.streams().size(); ++i) {
      if (r.streams()[i].id == id) return i;
    }
    return std::size_t{0};
  };
  aedat4::Packet p;
  bool any = false;
  std::vector<bool> timed(topics.size(), false);
  while (r.next(p)) {
    const std::size_t i = index_of(p.stream_id);
    TopicSummary& ts = topics[i];
    const auto& s = *p.stream;
    // messages: packets of events / frames, samples of IMU, elements of triggers
    if (s.type == "IMUS") {
      ts.messages += p.imu.size();
    } else if (s.type == "TRIG") {
      ts.messages += p.triggers;
      ts.triggers += p.triggers;
    } else {
      ++ts.messages;
    }
    ++sum.messages;
    if (ts.is_events) {
      ts.out_of_bounds += p.negative_coords;
      if (ts.width > 0) {
        ts.out_of_bounds += drop_out_of_bounds(p.events, 0, static_cast<std::uint32_t>(ts.width),
                                               static_cast<std::uint32_t>(ts.height));
      }
      if (p.events.empty()) ++ts.empty_messages;
      tally_events(p.events, ts, /*infer_size=*/s.width == 0);
    }
    if (p.has_time) {
      ts.t_first_ns = timed[i] ? std::min(ts.t_first_ns, p.t_first_ns) : p.t_first_ns;
      ts.t_last_ns = timed[i] ? std::max(ts.t_last_ns, p.t_last_ns) : p.t_last_ns;
      timed[i] = true;
      if (!ts.is_events) {
        ts.t_event_first_ns = ts.t_first_ns;
        ts.t_event_last_ns = ts.t_last_ns;
      }
      sum.t_begin_ns = any ? std::min(sum.t_begin_ns, p.t_first_ns) : p.t_first_ns;
      sum.t_end_ns = any ? std::max(sum.t_end_ns, p.t_last_ns) : p.t_last_ns;
      any = true;
    }
  }
  for (std::size_t i = 0; i < topics.size(); ++i) {
    TopicSummary& ts = topics[i];
    if (!timed[i]) {  // frames: their packets' time span from the data table
      if (const auto span = r.table_span(r.streams()[i].id)) {
        ts.t_first_ns = ts.t_event_first_ns = span->first;
        ts.t_last_ns = ts.t_event_last_ns = span->second;
      }
    }
    if (ts.messages > 1 && ts.t_last_ns > ts.t_first_ns) {
      ts.rate_hz = static_cast<double>(ts.messages - 1) / to_seconds(ts.t_last_ns - ts.t_first_ns);
    }
  }
  if (r.truncated_bytes() > 0) {
    sum.notes.push_back(fmt::format(
        "the file ends inside a packet: the last {} bytes were not read (a recording that was "
        "not closed)",
        r.truncated_bytes()));
  }
  if (!r.has_table()) sum.notes.push_back("no readable data table (packets read in file order)");
  return sum;
}

}  // namespace aquaev::io::detail
