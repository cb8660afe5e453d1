#include "aquaev/pipeline/live.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"

namespace aquaev::pipeline {

namespace {

std::uint64_t event_count(const StereoEventPacket& p) { return p.left.size() + p.right.size(); }

/// Merges a run of LivePackets into one (the arrival of the newest).
LivePacket merge_live(std::deque<LivePacket>& run) {
  if (run.size() == 1) return std::move(run.front());
  std::vector<StereoEventPacket> packets;
  packets.reserve(run.size());
  LivePacket out;
  out.merged = 0;
  for (auto& lp : run) {
    packets.push_back(std::move(lp.packet));
    out.merged += lp.merged;
    out.reduced_events += lp.reduced_events;
    out.arrival_ns = std::max(out.arrival_ns, lp.arrival_ns);
    out.at_end = out.at_end || lp.at_end;
  }
  out.packet = merge_packets(packets);
  return out;
}

}  // namespace

StereoEventPacket merge_packets(std::span<StereoEventPacket> packets) {
  StereoEventPacket out;
  if (packets.empty()) return out;
  std::size_t nl = 0, nr = 0, ni = 0, ng = 0;
  for (const auto& p : packets) {
    nl += p.left.size();
    nr += p.right.size();
    ni += p.imu.size();
    ng += p.ground_truth.size();
  }
  out.left.reserve(nl);
  out.right.reserve(nr);
  out.imu.reserve(ni);
  out.ground_truth.reserve(ng);
  for (const auto& p : packets) {
    out.left.insert(out.left.end(), p.left.begin(), p.left.end());
    out.right.insert(out.right.end(), p.right.begin(), p.right.end());
    out.imu.insert(out.imu.end(), p.imu.begin(), p.imu.end());
    out.ground_truth.insert(out.ground_truth.end(), p.ground_truth.begin(), p.ground_truth.end());
  }
  out.t_ref_ns = packets.back().t_ref_ns;
  return out;
}

std::uint64_t reduce_to_newest(EventArray& events, int width, int height,
                               std::vector<std::uint8_t>& mask) {
  const auto w = static_cast<std::size_t>(std::max(width, 0));
  const auto h = static_cast<std::size_t>(std::max(height, 0));
  const std::size_t plane = w * h;
  if (plane == 0 || events.empty()) return 0;
  if (mask.size() < 2 * plane) mask.assign(2 * plane, 0);
  auto slot = [&](const Event& e) -> std::uint8_t* {
    if (e.x >= w || e.y >= h) return nullptr;
    return &mask[(e.polarity ? plane : 0) + e.y * w + e.x];
  };
  // Newest first: the first event seen at a (pixel, polarity) is the one the surface keeps
  // (ties keep the later one in the array, which TimeSurface also ends with).
  std::size_t kept = events.size();
  for (std::size_t i = events.size(); i-- > 0;) {
    std::uint8_t* m = slot(events[i]);
    if (m != nullptr && *m != 0) continue;
    if (m != nullptr) *m = 1;
    events[--kept] = events[i];
  }
  const std::uint64_t removed = kept;
  events.erase(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(kept));
  for (const Event& e : events) {
    if (std::uint8_t* m = slot(e)) *m = 0;
  }
  return removed;
}

LiveQueue::LiveQueue(const LiveOptions& options, int left_width, int left_height, int right_width,
                     int right_height)
    : opt_(options), size_{left_width, left_height, right_width, right_height} {
  if (opt_.max_waiting_packets < 1 || opt_.max_queued_events < 1)
    throw ConfigError("live: max_waiting_packets and max_queued_events must be positive");
}

void LiveQueue::push(StereoEventPacket packet, TimeNs arrival_ns, bool at_end) {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;
    const std::uint64_t n = event_count(packet);
    stats_.packets_in += 1;
    stats_.events_in += n;
    stats_.imu_in += packet.imu.size();
    stats_.events_queued += n;
    waiting_.push_back(LivePacket{std::move(packet), arrival_ns, 1, 0, at_end});
    if (stats_.events_queued > static_cast<std::uint64_t>(opt_.max_queued_events)) reduce_locked();
    stats_.packets_queued = waiting_.size();
    stats_.max_packets_queued = std::max(stats_.max_packets_queued, waiting_.size());
    stats_.max_events_queued = std::max(stats_.max_events_queued, stats_.events_queued);
  }
  ready_.notify_one();
}

void LiveQueue::reduce_locked() {
  LivePacket all = merge_live(waiting_);
  waiting_.clear();
  const std::uint64_t removed = reduce_to_newest(all.packet.left, size_[0], size_[1], mask_) +
                                reduce_to_newest(all.packet.right, size_[2], size_[3], mask_);
  all.reduced_events += removed;
  stats_.events_reduced += removed;
  stats_.events_queued -= removed;
  stats_.reductions += 1;
  waiting_.push_back(std::move(all));
}

std::optional<LivePacket> LiveQueue::pop(std::chrono::nanoseconds timeout) {
  // Taken under the lock, merged outside it: a merge copies every event of the run, and the
  // producer (the arriving messages) must never wait for that.
  std::deque<LivePacket> run;
  {
    std::unique_lock lock(mutex_);
    if (!ready_.wait_for(lock, timeout, [this] { return !waiting_.empty() || closed_; }))
      return std::nullopt;
    if (waiting_.empty()) return std::nullopt;  // closed and drained
    if (waiting_.size() > static_cast<std::size_t>(opt_.max_waiting_packets)) {
      run.swap(waiting_);
    } else {
      run.push_back(std::move(waiting_.front()));
      waiting_.pop_front();
    }
    std::uint64_t n = 0, imu = 0;
    int merged = 0;
    for (const auto& lp : run) {
      n += event_count(lp.packet);
      imu += lp.packet.imu.size();
      merged += lp.merged;
    }
    stats_.frames_out += 1;
    if (merged > 1) {
      stats_.merged_frames += 1;
      stats_.merged_packets += static_cast<std::uint64_t>(merged);
    }
    stats_.events_out += n;
    stats_.imu_out += imu;
    stats_.events_queued -= n;
    stats_.packets_queued = waiting_.size();
  }
  return merge_live(run);
}

void LiveQueue::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  ready_.notify_all();
}

bool LiveQueue::closed_and_empty() const {
  std::lock_guard lock(mutex_);
  return closed_ && waiting_.empty();
}

LiveQueueStats LiveQueue::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

LiveInput::LiveInput(const io::SourceOptions& options, bool has_right, bool has_imu,
                     LiveQueue& queue)
    : opt_(options), queue_(queue), pk_(options, has_right, has_imu) {}

void LiveInput::on_message(io::StreamRole role, std::string_view type, std::string_view md5,
                           std::span<const std::uint8_t> bytes, TimeNs arrival_ns) {
  if (role == io::StreamRole::kGroundTruth)
    throw InputError("live input: ground truth is not an input of the live node");
  const auto r = static_cast<std::size_t>(role);
  const io::rosmsg::Kind kind = io::rosmsg::kind_of(type, md5);
  auto& stream = streams_[r];
  if (!stream || stream->kind() != kind) {
    try {
      stream.emplace(role, kind);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{} messages of type {} (md5 {}): {}", io::to_string(role), type,
                                   md5, e.what()));
    }
  }
  const io::StreamPush push = stream->push(bytes, pk_, opt_.drop_out_of_bounds);
  {
    std::lock_guard lock(stats_mutex_);
    stats_.messages[r] += 1;
    // A gap in header.seq: messages lost before they reached us (a publisher's queue overflowed,
    // a driver dropped them). A step back is a restarted publisher, not a loss.
    auto& last = last_seq_[r];
    if (last && push.seq > *last + 1) stats_.lost_messages += push.seq - *last - 1;
    last = push.seq;
    stats_.events_received += push.events;
    if (push.events > 0) stats_.newest_event_ns = std::max(stats_.newest_event_ns, push.t_last_ns);
  }
  if (role != io::StreamRole::kImu && push.events > 0)
    arrivals_[r].push_back(Arrival{push.t_last_ns, arrival_ns});
  cut_ready(arrival_ns, false);
}

TimeNs LiveInput::arrival_of(const StereoEventPacket& p, TimeNs now_ns) {
  // The packet's last event arrived with the first message (in arrival order) that reached its
  // time; the later of the two cameras. A packet without events: now.
  TimeNs arrival = std::numeric_limits<TimeNs>::min();
  const std::array<const EventArray*, 2> cams{&p.left, &p.right};
  for (std::size_t c = 0; c < 2; ++c) {
    if (cams[c]->empty()) continue;
    const TimeNs t_last = cams[c]->back().t_ns;
    for (const Arrival& a : arrivals_[c]) {
      if (a.t_last_ns >= t_last) {
        arrival = std::max(arrival, a.arrival_ns);
        break;
      }
    }
  }
  for (auto& q : arrivals_) {
    while (!q.empty() && q.front().t_last_ns <= p.t_ref_ns) q.pop_front();
  }
  return arrival == std::numeric_limits<TimeNs>::min() ? now_ns : arrival;
}

void LiveInput::cut_ready(TimeNs now_ns, bool at_end) {
  while (auto p = pk_.next()) {
    const TimeNs arrival = arrival_of(*p, now_ns);
    queue_.push(std::move(*p), arrival, at_end);
    std::lock_guard lock(stats_mutex_);
    stats_.packets_cut += 1;
    stats_.packetizer = pk_.stats();
  }
  std::lock_guard lock(stats_mutex_);
  stats_.packetizer = pk_.stats();
}

void LiveInput::finish(TimeNs now_ns) {
  pk_.finish();
  cut_ready(now_ns, true);
  queue_.close();
}

LiveInputStats LiveInput::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

double SampleStats::quantile(double q) const {
  if (samples_.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> s = samples_;
  const auto n = s.size();
  const auto rank = static_cast<std::size_t>(
      std::clamp(std::ceil(q * static_cast<double>(n)), 1.0, static_cast<double>(n)));
  std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(rank - 1), s.end());
  return s[rank - 1];
}

double SampleStats::max() const {
  if (samples_.empty()) return std::numeric_limits<double>::quiet_NaN();
  return *std::max_element(samples_.begin(), samples_.end());
}

nlohmann::json SampleStats::to_json() const {
  nlohmann::json j{{"samples", samples_.size()}};
  const auto put = [&](const char* key, double v) {
    j[key] = samples_.empty() ? nlohmann::json() : nlohmann::json(v);
  };
  put("p50", quantile(0.5));
  put("p90", quantile(0.9));
  put("p99", quantile(0.99));
  put("max", max());
  return j;
}

}  // namespace aquaev::pipeline
