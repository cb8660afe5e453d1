#pragma once
/// \file Live operation without ROS: messages as they arrive -> the offline decoders and
/// Packetizer (io/ros_stream.hpp) -> a bounded queue with the overload policy -> the pipeline.
/// The ROS node (ros/) only moves bytes in and poses out; everything here is tested without ROS.
///
/// Overload policy (docs/ros.md): no event is ever dropped. When more than
/// live.max_waiting_packets packets wait, the next frame takes all of them as one merged packet;
/// when the queue holds more than live.max_queued_events events, the waiting packets are merged
/// and reduced to the newest event per pixel and polarity (what the time surfaces keep). Every
/// event is accounted for: events_in = events_out + events_reduced + events_queued.

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "aquaev/core/types.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/packetizer.hpp"
#include "aquaev/io/ros_stream.hpp"
#include "aquaev/pipeline/live_options.hpp"

namespace aquaev::pipeline {

/// One frame's input as the queue hands it out.
struct LivePacket {
  StereoEventPacket packet;
  TimeNs arrival_ns = 0;             ///< when the packet's last event arrived (the caller's clock)
  int merged = 1;                    ///< input packets in it (1 = not merged)
  std::uint64_t reduced_events = 0;  ///< events left out by the newest-per-pixel reduction
  /// Cut when the input ended (LiveInput::finish): its last event waited for data that never
  /// came, so its lag and latency measure the shutdown, not the pipeline.
  bool at_end = false;
};

/// Cumulative figures of a LiveQueue.
struct LiveQueueStats {
  std::uint64_t packets_in = 0;      ///< packets pushed
  std::uint64_t frames_out = 0;      ///< LivePackets handed out
  std::uint64_t merged_frames = 0;   ///< of those, the ones holding more than one packet
  std::uint64_t merged_packets = 0;  ///< packets that went out inside a merged frame
  std::uint64_t reductions = 0;      ///< times the event bound made the queue reduce
  std::uint64_t events_in = 0;       ///< events pushed (both cameras)
  std::uint64_t events_out = 0;      ///< events handed out
  std::uint64_t events_reduced = 0;  ///< events left out by reductions (a newer event at the
                                     ///< same pixel and polarity was kept)
  std::uint64_t events_queued = 0;   ///< events waiting now
  std::size_t packets_queued = 0;    ///< packets waiting now
  std::size_t max_packets_queued = 0;
  std::uint64_t max_events_queued = 0;
  std::uint64_t imu_in = 0, imu_out = 0;  ///< IMU samples (never reduced)
};

/// Concatenates consecutive packets (time order) into one: every event, IMU sample and pose;
/// t_ref of the last.
StereoEventPacket merge_packets(std::span<StereoEventPacket> packets);

/// Keeps the newest event per pixel and polarity of a time-ordered array (order preserved);
/// returns how many were removed. Events outside width x height are kept. `mask` is scratch
/// space (2 * width * height, zero on entry and on return).
std::uint64_t reduce_to_newest(EventArray& events, int width, int height,
                               std::vector<std::uint8_t>& mask);

/// The queue between the arriving input (one producer thread) and the pipeline (one consumer
/// thread). Thread-safe.
class LiveQueue {
 public:
  /// Sensor sizes of the two cameras (for the reduction).
  LiveQueue(const LiveOptions& options, int left_width, int left_height, int right_width,
            int right_height);

  /// Adds a complete packet whose last event arrived at `arrival_ns` (`at_end`: cut because the
  /// input ended). Reduces the waiting packets when the events held exceed the bound. Ignored
  /// after close().
  void push(StereoEventPacket packet, TimeNs arrival_ns, bool at_end = false);
  /// The next frame: waits up to `timeout` for a packet. With more than max_waiting_packets
  /// waiting, all of them merged into one. nullopt on timeout, or when closed and empty.
  std::optional<LivePacket> pop(std::chrono::nanoseconds timeout);
  /// No more pushes; pop() returns what is left, then nullopt.
  void close();
  [[nodiscard]] bool closed_and_empty() const;
  [[nodiscard]] LiveQueueStats stats() const;

 private:
  void reduce_locked();

  LiveOptions opt_;
  std::array<int, 4> size_;  // left w, h, right w, h
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<LivePacket> waiting_;
  bool closed_ = false;
  LiveQueueStats stats_;
  std::vector<std::uint8_t> mask_;
};

/// Cumulative figures of a LiveInput.
struct LiveInputStats {
  io::SourceStats packetizer;               ///< the offline counters (late, out of bounds, ...)
  std::array<std::uint64_t, 3> messages{};  ///< per role: left, right, IMU
  std::uint64_t events_received = 0;        ///< events decoded (after the out-of-bounds drop)
  std::uint64_t lost_messages = 0;          ///< missing header.seq numbers (every input topic)
  std::uint64_t packets_cut = 0;            ///< packets handed to the queue
  TimeNs newest_event_ns = 0;               ///< latest event time received
};

/// The input side: each arriving message of the left / right event topics or the IMU topic is
/// decoded by the offline RosStream (same decoders, same checks) into the offline Packetizer;
/// every packet it cuts goes into the LiveQueue with the arrival time of its last event. Not
/// thread-safe except stats(): call on_message/finish from one thread.
class LiveInput {
 public:
  LiveInput(const io::SourceOptions& options, bool has_right, bool has_imu, LiveQueue& queue);

  /// One serialised message; `type` / `md5` from its connection header are checked as a bag's
  /// are (InputError for a type the reader does not decode). `arrival_ns` on the queue's clock.
  void on_message(io::StreamRole role, std::string_view type, std::string_view md5,
                  std::span<const std::uint8_t> bytes, TimeNs arrival_ns);
  /// The input has ended: cuts what the packetizer still holds and closes the queue.
  void finish(TimeNs now_ns);
  [[nodiscard]] LiveInputStats stats() const;

 private:
  struct Arrival {
    TimeNs t_last_ns;
    TimeNs arrival_ns;
  };
  void cut_ready(TimeNs now_ns, bool at_end);
  TimeNs arrival_of(const StereoEventPacket& p, TimeNs now_ns);

  io::SourceOptions opt_;
  LiveQueue& queue_;
  io::Packetizer pk_;
  std::array<std::optional<io::RosStream>, 3> streams_;
  std::array<std::deque<Arrival>, 2> arrivals_;
  std::array<std::optional<std::uint32_t>, 3> last_seq_;
  mutable std::mutex stats_mutex_;
  LiveInputStats stats_;
};

/// Percentiles of a series of samples (latency, lag) [ms].
class SampleStats {
 public:
  void add(double v) { samples_.push_back(v); }
  [[nodiscard]] std::size_t count() const { return samples_.size(); }
  /// The q-quantile (0..1) by nearest rank; NaN without samples.
  [[nodiscard]] double quantile(double q) const;
  [[nodiscard]] double max() const;
  /// {"samples", "p50", "p90", "p99", "max"} (p* null without samples).
  [[nodiscard]] nlohmann::json to_json() const;

 private:
  std::vector<double> samples_;
};

}  // namespace aquaev::pipeline
