/// Recordings made of topics (ROS1 bags, rosbag2): topic selection, decoding, packetizing and the
/// inspect summary, the same for every such format; only the reader and the serialisation differ.

#include "topic_source.hpp"

#include <algorithm>
#include <cctype>
#include <set>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/cdr.hpp"
#include "aquaev/io/packetizer.hpp"

#include "sources.hpp"

namespace aquaev::io::detail {

std::vector<std::string> recovery_warnings(const RecoveryReport& r) {
  std::vector<std::string> w = r.notes;
  if (r.damaged_chunks > 0 || r.lost_messages > 0 || r.skipped_bytes > 0 ||
      r.recovered_messages > 0) {
    w.push_back(fmt::format(
        "recovery: {} damaged chunks skipped, {} bytes not read, {} messages known lost, {} "
        "messages recovered from a cut-off chunk",
        r.damaged_chunks, r.skipped_bytes, r.lost_messages, r.recovered_messages));
  }
  return w;
}

namespace {

using rosmsg::Kind;

std::string describe_topics(const TopicMap& topics) {
  std::string s;
  for (const auto& [name, t] : topics)
    s += fmt::format("{}{} ({})", s.empty() ? "" : ", ", name, t.type);
  return s.empty() ? "none" : s;
}

class TopicSource final : public PacketizedSource {
 public:
  TopicSource(std::unique_ptr<MessageStream> stream, const MessageCodec& codec,
              const std::string& path, const std::string& format, const SourceOptions& options)
      : path_(path), format_(format), opt_(options), codec_(codec), stream_(std::move(stream)) {
    try {
      setup();
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw InputError(fmt::format("{}: {}", path, e.what()));
    }
  }

  [[nodiscard]] SourceStats stats() const override {
    SourceStats s = pk_->stats();
    const RecoveryReport r = stream_->recovery();
    s.damaged_chunks = r.damaged_chunks;
    s.lost_messages = r.lost_messages;
    s.skipped_bytes = r.skipped_bytes;
    return s;
  }

 private:
  struct Stream {
    std::string topic;
    RosStream feed;
  };

  void setup() {
    const TopicMap& topics = stream_->topics();
    const std::string listing = describe_topics(topics);
    auto require = [&](const std::string& topic, const char* what,
                       auto accept) -> const TopicInfo& {
      auto it = topics.find(topic);
      if (it == topics.end()) {
        throw InputError(
            fmt::format("{}: no {} topic '{}'; the bag has: {}", path_, what, topic, listing));
      }
      if (!accept(it->second.kind)) {
        throw InputError(fmt::format(
            "{}: topic '{}' has type {}{}, which is not a known {} type; the bag has: {}", path_,
            topic, it->second.type,
            it->second.md5.empty() ? std::string() : fmt::format(" (md5 {})", it->second.md5), what,
            listing));
      }
      return it->second;
    };
    std::vector<std::string> notes;

    // Left events (required; "" = the first event topic).
    std::string left = opt_.left_topic;
    if (left.empty()) {
      for (const auto& [name, t] : topics) {
        if (rosmsg::is_event_kind(t.kind)) {
          left = name;
          break;
        }
      }
      if (left.empty())
        throw InputError(fmt::format("{}: no event topic; the bag has: {}", path_, listing));
    }
    const auto& lt = require(left, "event", rosmsg::is_event_kind);
    add_stream(left, StreamRole::kLeft, lt.kind);
    info_.left_name = left;

    // Right events (optional: absent = monocular).
    std::string right = opt_.right_topic;
    if (!right.empty() && right == left)
      throw InputError(fmt::format("{}: right_topic equals left_topic '{}'", path_, left));
    if (!right.empty() && topics.count(right) == 0) {
      notes.push_back(fmt::format("right topic '{}' not in the bag", right));
      right.clear();
    }
    if (!right.empty()) {
      const auto& rt = require(right, "event", rosmsg::is_event_kind);
      add_stream(right, StreamRole::kRight, rt.kind);
      info_.right_name = right;
    }

    // IMU (optional).
    std::string imu = opt_.imu_topic;
    if (!imu.empty() && topics.count(imu) == 0) {
      notes.push_back(fmt::format("IMU topic '{}' not in the bag", imu));
      imu.clear();
    }
    if (!imu.empty()) {
      require(imu, "IMU", [](Kind k) { return k == Kind::kImu; });
      add_stream(imu, StreamRole::kImu, Kind::kImu);
      info_.imu_name = imu;
    }

    // Ground truth: "" = auto-detect a pose topic, "none" = off.
    std::string gt = opt_.gt_topic;
    if (gt.empty()) gt = auto_pose_topic(topics);
    if (gt == "none") gt.clear();
    if (!gt.empty()) {
      const auto& g = require(gt, "ground-truth pose", rosmsg::is_pose_kind);
      add_stream(gt, StreamRole::kGroundTruth, g.kind);
      info_.gt_name = gt;
    }

    info_.format = format_;
    info_.has_right = !info_.right_name.empty();
    info_.has_imu = !info_.imu_name.empty();
    info_.has_ground_truth = !info_.gt_name.empty();

    std::vector<std::uint32_t> selected;
    for (const auto& [name, s] : streams_) {
      for (std::uint32_t c : topics.at(name).conns) {
        selected.push_back(c);
        by_conn_[c] = &streams_.at(name);
      }
    }
    stream_->select(selected);
    info_.t_begin_ns = stream_->begin_ns();
    info_.t_end_ns = stream_->end_ns();
    read_first_left(topics.at(left).conns, lt.kind, notes);

    info_.summary = fmt::format(
        "{} {}: left {} ({}){}, {}, IMU {}, ground truth {}, sensor {}x{}", format_, path_, left,
        lt.type, info_.has_right ? fmt::format(", right {}", info_.right_name) : "",
        info_.has_right ? "stereo" : "monocular", info_.has_imu ? info_.imu_name : "none",
        info_.has_ground_truth ? info_.gt_name : "none", info_.width, info_.height);
    for (const auto& n : notes) info_.summary += "; " + n;
    info_.warnings = recovery_warnings(stream_->recovery());
    pk_ = std::make_unique<Packetizer>(opt_, info_.has_right, info_.has_imu);
  }

  static std::string auto_pose_topic(const TopicMap& topics) {
    std::vector<std::string> poses;
    for (const auto& [name, t] : topics) {
      if (rosmsg::is_pose_kind(t.kind)) poses.push_back(name);
    }
    if (poses.empty()) return "none";
    for (const char* hint : {"gt", "ground", "vicon", "mocap", "optitrack", "qualisys"}) {
      for (const auto& p : poses) {
        std::string lower = p;
        std::transform(lower.begin(), lower.end(), lower.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        if (lower.find(hint) != std::string::npos) return p;
      }
    }
    return poses.front();
  }

  void add_stream(const std::string& topic, StreamRole role, Kind kind) {
    streams_.emplace(topic, Stream{topic, RosStream(role, kind, codec_)});
  }

  /// The sensor size from the first left message (a second reader: playback has not started).
  /// Drivers state the same size in every message; 0 there means unknown. When its events are
  /// stamped by another clock than the recorder's (more than 1 s off the record times, as in a
  /// bag replayed and re-recorded), the time span is given in event time, so that times "from the
  /// start of the input" mean the events' start.
  void read_first_left(const std::vector<std::uint32_t>& left_conns, Kind kind,
                       std::vector<std::string>& notes) {
    auto scan = stream_->reopen();
    scan->select(left_conns);
    StreamMessage m;
    EventDecoder first(kind, codec_);
    EventArray events;
    for (int tries = 0; tries < 100 && scan->next(m); ++tries) {
      const EventMessageInfo msg = first.decode(m.data, events, false);
      if (tries == 0) {
        info_.width = static_cast<int>(msg.width);
        info_.height = static_cast<int>(msg.height);
      }
      if (!events.empty()) break;
    }
    if (events.empty() || info_.t_end_ns <= info_.t_begin_ns) return;
    const TimeNs t_event = events.front().t_ns;
    TimeNs off = 0, span = 0, end = 0;  // overflow (times from damaged data): no shift
    if (__builtin_sub_overflow(t_event, info_.t_begin_ns, &off) ||
        __builtin_sub_overflow(info_.t_end_ns, info_.t_begin_ns, &span) ||
        __builtin_add_overflow(t_event, span, &end))
      return;
    if (off > kNsPerSecond || off < -kNsPerSecond) {
      info_.t_end_ns = end;
      info_.t_begin_ns = t_event;
      notes.push_back(fmt::format(
          "event times are {:.3f} s off the record times (stamped by another clock): time span "
          "in event time",
          to_seconds(off)));
    }
  }

  /// Reads and decodes one message; false at the end of the recording.
  bool read_more() override {
    StreamMessage m;
    if (!stream_->next(m)) return false;
    auto it = by_conn_.find(m.conn);
    if (it == by_conn_.end()) return true;  // not selected (a reader that cannot filter)
    Stream& s = *it->second;
    try {
      s.feed.push(m.data, *pk_, opt_.drop_out_of_bounds);
    } catch (const std::exception& e) {
      throw InputError(fmt::format("{}: topic {}: {}", path_, s.topic, e.what()));
    }
    return true;
  }

  std::string path_, format_;
  SourceOptions opt_;
  const MessageCodec& codec_;
  std::unique_ptr<MessageStream> stream_;
  std::map<std::string, Stream> streams_;
  std::map<std::uint32_t, Stream*> by_conn_;
};

}  // namespace

std::unique_ptr<EventSource> open_topic_source(std::unique_ptr<MessageStream> stream,
                                               const MessageCodec& codec, const std::string& path,
                                               const std::string& format,
                                               const SourceOptions& options) {
  return std::make_unique<TopicSource>(std::move(stream), codec, path, format, options);
}

InputSummary inspect_topics(MessageStream& stream, const MessageCodec& codec,
                            const std::string& path, const std::string& format,
                            std::uint64_t file_bytes) {
  InputSummary sum;
  sum.path = path;
  sum.format = format;
  sum.file_bytes = file_bytes;
  std::vector<EventDecoder> decoders;
  std::vector<std::set<std::string>> encodings;
  std::map<std::uint32_t, std::size_t> by_conn;
  for (const auto& [name, t] : stream.topics()) {
    for (std::uint32_t c : t.conns) by_conn[c] = sum.topics.size();
    TopicSummary ts;
    ts.name = name;
    ts.type = t.type;
    ts.md5 = t.md5;
    ts.decoded = t.kind != Kind::kUnknown;
    ts.is_events = rosmsg::is_event_kind(t.kind);
    sum.topics.push_back(ts);
    decoders.emplace_back(t.kind, codec);
    encodings.emplace_back();
  }
  sum.t_begin_ns = stream.begin_ns();
  sum.t_end_ns = stream.end_ns();
  EventArray events;
  StreamMessage m;
  while (stream.next(m)) {
    const auto at = by_conn.find(m.conn);
    if (at == by_conn.end()) continue;
    const std::size_t i = at->second;
    TopicSummary& ts = sum.topics[i];
    const TimeNs t = m.t_ns;
    ts.t_first_ns = ts.messages == 0 ? t : std::min(ts.t_first_ns, t);
    ts.t_last_ns = std::max(ts.t_last_ns, t);
    ++ts.messages;
    ++sum.messages;
    const Kind kind = decoders[i].kind();
    if (kind == Kind::kUnknown) continue;
    try {
      if (rosmsg::is_event_kind(kind)) {
        events.clear();
        const EventMessageInfo info = decoders[i].decode(m.data, events, true);
        ts.out_of_bounds += info.out_of_bounds;
        if (kind == Kind::kEventPacket) encodings[i].insert(info.encoding);
        if (info.width > 0) {
          ts.width = static_cast<int>(info.width);
          ts.height = static_cast<int>(info.height);
        }
        if (events.empty()) ++ts.empty_messages;
        tally_events(events, ts, /*infer_size=*/false);
        if (kind == Kind::kEventPacket) ts.triggers = decoders[i].packet_counts().triggers;
      } else {
        const TimeNs ts_ns =
            kind == Kind::kImu ? codec.imu(m.data).t_ns : codec.pose(kind, m.data).t_ns;
        if (ts.messages == 1) ts.t_event_first_ns = ts_ns;
        ts.t_event_last_ns = ts_ns;
      }
    } catch (const std::exception& e) {
      throw InputError(fmt::format("{}: topic {}: {}", path, ts.name, e.what()));
    }
  }
  for (std::size_t i = 0; i < sum.topics.size(); ++i) {
    TopicSummary& ts = sum.topics[i];
    if (ts.messages > 1 && ts.t_last_ns > ts.t_first_ns) {
      ts.rate_hz = static_cast<double>(ts.messages - 1) / to_seconds(ts.t_last_ns - ts.t_first_ns);
    }
    for (const auto& e : encodings[i]) ts.encoding += (ts.encoding.empty() ? "" : ",") + e;
  }
  sum.recovery = stream.recovery();
  return sum;
}

}  // namespace aquaev::io::detail
