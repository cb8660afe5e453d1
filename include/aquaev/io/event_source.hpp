#pragma once
/// \file One interface for every event input (ROS1 bag, rosbag2, Event Camera Dataset folder,
/// HDF5, Prophesee RAW, AEDAT 4.0), chosen by a factory from the input's content or an explicit
/// format.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aquaev/core/params.hpp"
#include "aquaev/core/types.hpp"

namespace aquaev::io {

/// Where to find the streams in an input and how to cut them into packets.
struct SourceOptions {
  std::string format = "auto";  ///< auto | rosbag | rosbag2 | ecd | hdf5 | raw | aedat4
  std::string left_topic = "/davis_left/events";    ///< "" = the first event topic (bags)
  std::string right_topic = "/davis_right/events";  ///< "" for monocular input; absent in the
                                                    ///< input = monocular (said in info());
                                                    ///< HDF5 DSEC/TUM-VIE: the right file
  std::string imu_topic = "/davis_left/imu";        ///< "" for none
  std::string gt_topic = "";                        ///< "" = auto-detect a pose topic, "none" = off
  double packet_rate_hz = 60.0;                     ///< packets per second of data
  bool follow_left_messages = false;  ///< one packet per left event message instead of a rate
  double sort_window_ms = 5.0;        ///< out-of-order events within this window are re-sorted
  bool drop_out_of_bounds = true;     ///< drop (and count) events outside the sensor size
  double max_lookahead_ms = 500.0;    ///< cut a packet anyway when left data is this far ahead
                                      ///< of it (a stalled stream cannot make memory grow)
  double imu_gap_periods = 5.0;      ///< an IMU step longer than this many nominal periods is a gap
  double max_empty_gap_ms = 1000.0;  ///< a longer stretch without any data is skipped (counted)
                                     ///< instead of filled with empty packets
  /// RAW / AEDAT4: a second file holding the right camera ("" = none; relative paths are also
  /// looked up beside the left file). right_topic then names its event stream (AEDAT4).
  std::string right_file = "";
  std::int64_t right_time_offset_ns = 0;  ///< added to the right file's times (to the left clock)
  /// RAW / AEDAT4: IMU samples from a CSV file `t_ns,ax,ay,az,gx,gy,gz` (ns, m/s^2, rad/s;
  /// "" = none); it replaces an IMU stream of the left file.
  std::string imu_file = "";

  template <class V>
  void visit(V& v) {
    params::choice(v, "format", format,
                   {{"auto", std::string("auto")},
                    {"rosbag", std::string("rosbag")},
                    {"rosbag2", std::string("rosbag2")},
                    {"ecd", std::string("ecd")},
                    {"hdf5", std::string("hdf5")},
                    {"raw", std::string("raw")},
                    {"aedat4", std::string("aedat4")}});
    v("left_topic", left_topic);
    v("right_topic", right_topic);
    v("imu_topic", imu_topic);
    v("gt_topic", gt_topic);
    v("packet_rate_hz", packet_rate_hz, params::positive());
    v("follow_left_messages", follow_left_messages);
    v("sort_window_ms", sort_window_ms, params::non_negative());
    v("drop_out_of_bounds", drop_out_of_bounds);
    v("max_lookahead_ms", max_lookahead_ms, params::non_negative());
    v("imu_gap_periods", imu_gap_periods, params::greater_than(1.0));
    v("max_empty_gap_ms", max_empty_gap_ms, params::positive());
    v("right_file", right_file);
    v("right_time_offset_ns", right_time_offset_ns, params::in(-1e18, 1e18));
    v("imu_file", imu_file);
  }
  friend bool operator==(const SourceOptions&, const SourceOptions&) = default;
};

/// Sensor facts a source knows after opening.
struct SourceInfo {
  std::string format;
  int width = 0, height = 0;  ///< sensor size (0 = unknown)
  bool has_right = false, has_imu = false, has_ground_truth = false;
  TimeNs t_begin_ns = 0, t_end_ns = 0;
  /// The streams used, e.g. "/davis_left/events"; empty when absent.
  std::string left_name, right_name, imu_name, gt_name;
  /// One line for people: what was found and chosen, "monocular" when there is no right stream.
  std::string summary;
  /// Problems found on opening, one line each (no index, a cut-off file, damaged chunks...);
  /// empty for an intact input. Damage found later is counted in SourceStats.
  std::vector<std::string> warnings;
};

/// Counted problems: never silent, never fatal unless the data is unusable.
struct SourceStats {
  std::uint64_t events_left = 0, events_right = 0, imu_samples = 0, poses = 0;
  std::uint64_t resorted_events = 0;      ///< out-of-order events fixed inside the sort window
  std::uint64_t dropped_late_events = 0;  ///< older than the sort window allows (dropped, counted)
  std::uint64_t dropped_out_of_bounds = 0;
  std::uint64_t empty_messages = 0;
  std::uint64_t imu_gaps = 0;          ///< gaps longer than imu_gap_periods sample periods
  std::uint64_t imu_out_of_order = 0;  ///< IMU samples that arrived out of time order (re-sorted)
  std::uint64_t messages = 0;          ///< input messages (or text lines) read
  std::uint64_t packets = 0;           ///< packets returned by next()
  std::uint64_t skipped_gaps = 0;      ///< stretches longer than max_empty_gap_ms skipped
  std::uint64_t triggers = 0;          ///< external-trigger words / elements (not events)
  std::uint64_t skipped_words = 0;     ///< undecodable units: unknown EVT words, events before
                                       ///< the first full time stamp, AEDAT4 elements whose time
                                       ///< does not fit
  std::uint64_t damaged_chunks = 0;    ///< chunks / records of the input skipped as unreadable
  std::uint64_t lost_messages = 0;     ///< messages an index lists in the skipped chunks
  std::uint64_t skipped_bytes = 0;     ///< input bytes not read or not decoded: damage, garbage,
                                       ///< a cut-off tail (a word or packet the file ends inside)
};

/// A lazy stream of stereo packets. Memory does not grow with the input's length.
class EventSource {
 public:
  virtual ~EventSource() = default;
  /// The next packet, or nullopt at the end of the input.
  virtual std::optional<StereoEventPacket> next() = 0;
  [[nodiscard]] virtual SourceInfo info() const = 0;
  [[nodiscard]] virtual SourceStats stats() const = 0;
};

/// The values of SourceOptions::format: "auto", then the readers' formats.
const std::vector<std::string>& input_formats();

/// Opens `path` (a ROS1 bag, a rosbag2 folder or file, an ECD folder, an HDF5, Prophesee RAW or
/// AEDAT4 file). Throws InputError with a clear message (e.g. a missing topic lists the topics
/// that exist).
std::unique_ptr<EventSource> open_event_source(const std::string& path,
                                               const SourceOptions& options);

}  // namespace aquaev::io
