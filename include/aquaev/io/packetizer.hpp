#pragma once
/// \file Cuts time-ordered streams (left/right events, IMU, ground truth) into StereoEventPackets.
/// Shared by every EventSource: a reader pushes what it decoded, the packetizer says when the
/// next packet is complete and cuts it. Events are re-sorted within a bounded window; memory is
/// bounded by the window plus the lookahead, never by the input's length.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/io/event_source.hpp"

namespace aquaev::io {

/// Turns pushed data into packets. Packet k (k = 1, 2, ...) ends at
/// t_ref_k = t_start + round(k * 1e9 / packet_rate_hz) with t_start = (first event of the first
/// left message) - 1 ns (of the right one when there is no left event at all),
/// and holds the events in (t_ref_{k-1}, t_ref_k] (packet 1 also everything earlier); with
/// follow_left_messages, t_ref is the latest event time of each left message instead.
/// A packet is cut once every event stream has data past t_ref + sort_window (IMU: past t_ref),
/// or the left stream is max_lookahead past it, or the input has ended.
class Packetizer {
 public:
  Packetizer(const SourceOptions& options, bool has_right, bool has_imu);

  /// Events of one message of camera 0 (left) or 1 (right). Events at or before an already cut
  /// t_ref are dropped and counted (late); the rest are merged in time order.
  void add_events(int camera, std::span<const Event> events);
  /// Marks the end of one left message (its latest event is a boundary in follow mode).
  void end_left_message();
  void add_imu(const ImuSample& s);
  void add_pose(const PoseStamped& p);
  void count_empty_message() { ++stats_.empty_messages; }
  void count_message() { ++stats_.messages; }
  /// Counts out-of-bounds events the reader dropped.
  void count_out_of_bounds(std::uint64_t n) { stats_.dropped_out_of_bounds += n; }
  /// No more input will come.
  void finish();

  /// True when next() would return a packet without more input.
  [[nodiscard]] bool ready() const;
  /// Cuts the next packet if ready(); nullopt when more input is needed or (after finish) at
  /// the end.
  std::optional<StereoEventPacket> next();
  /// True after finish() once every event was handed out.
  [[nodiscard]] bool done() const;

  [[nodiscard]] const SourceStats& stats() const { return stats_; }
  /// Events currently held (for memory checks).
  [[nodiscard]] std::size_t buffered_events() const;

 private:
  struct EventStream {
    std::vector<Event> buf;
    std::size_t head = 0;
    TimeNs max_t = 0;
    bool any = false;
    [[nodiscard]] std::size_t size() const { return buf.size() - head; }
  };
  void push(EventStream& s, std::span<const Event> events);
  [[nodiscard]] std::optional<TimeNs> next_boundary() const;
  void take(EventStream& s, TimeNs t_ref, EventArray& out);
  void skip_gap();

  SourceOptions opt_;
  bool has_right_, has_imu_;
  TimeNs window_ns_, lookahead_ns_;
  EventStream left_, right_;
  std::deque<ImuSample> imu_;
  std::deque<PoseStamped> gt_;
  TimeNs imu_max_t_ = 0;
  bool imu_any_ = false;
  TimeNs imu_last_t_ = 0;
  std::vector<TimeNs> imu_first_dts_;
  TimeNs imu_period_ns_ = 0;
  std::deque<TimeNs> left_boundaries_;
  TimeNs pending_left_max_ = 0;
  bool pending_left_any_ = false;
  bool started_ = false;
  TimeNs t_start_ = 0;
  std::int64_t k_ = 0;
  TimeNs last_ref_;
  bool finished_ = false;
  SourceStats stats_;
};

}  // namespace aquaev::io
