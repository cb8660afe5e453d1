#pragma once
/// \file Internal: the readers behind open_event_source / inspect_input, one per format.

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "aquaev/core/types.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"
#include "aquaev/io/packetizer.hpp"

namespace aquaev::io::detail {

std::unique_ptr<EventSource> open_rosbag(const std::string& path, const SourceOptions& options);
InputSummary inspect_rosbag(const std::string& path);

std::unique_ptr<EventSource> open_rosbag2(const std::string& path, const SourceOptions& options);
InputSummary inspect_rosbag2(const std::string& path);

std::unique_ptr<EventSource> open_ecd(const std::string& path, const SourceOptions& options);
InputSummary inspect_ecd(const std::string& path);

std::unique_ptr<EventSource> open_hdf5(const std::string& path, const SourceOptions& options);
InputSummary inspect_hdf5(const std::string& path);

/// Prophesee RAW / AEDAT4 files (format "raw" | "aedat4"), with input.right_file and
/// input.imu_file (camera_file_source.cpp).
std::unique_ptr<EventSource> open_camera_files(const std::string& path, const std::string& format,
                                               const SourceOptions& options);
InputSummary inspect_raw(const std::string& path);
InputSummary inspect_aedat4(const std::string& path);

/// Adds one batch of decoded events to a topic's inspect counts: events, ON/OFF, events older than
/// the topic's latest so far (out_of_order), and the first / latest event time
/// (t_event_last_ns is the running maximum). With infer_size, width/height grow to cover the
/// events (formats that do not state the sensor size).
inline void tally_events(const EventArray& events, TopicSummary& ts, bool infer_size) {
  for (const Event& e : events) {
    if (ts.events == 0) {
      ts.t_event_first_ns = ts.t_event_last_ns = e.t_ns;
    } else if (e.t_ns < ts.t_event_last_ns) {
      ++ts.out_of_order;
    } else {
      ts.t_event_last_ns = e.t_ns;
    }
    ++ts.events;
    ++(e.polarity ? ts.on : ts.off);
    if (infer_size) {
      ts.width = std::max(ts.width, static_cast<int>(e.x) + 1);
      ts.height = std::max(ts.height, static_cast<int>(e.y) + 1);
    }
  }
}

/// Removes events with x >= width or y >= height from events[from, end); returns how many.
/// A zero width or height means unknown: nothing is removed.
inline std::uint64_t drop_out_of_bounds(EventArray& events, std::size_t from, std::uint32_t width,
                                        std::uint32_t height) {
  if (width == 0 || height == 0) return 0;
  auto first = events.begin() + static_cast<std::ptrdiff_t>(from);
  auto kept = std::remove_if(first, events.end(), [width, height](const Event& e) {
    return e.x >= width || e.y >= height;
  });
  const auto n = static_cast<std::uint64_t>(events.end() - kept);
  events.erase(kept, events.end());
  return n;
}

/// A source whose reader feeds a Packetizer: next() reads until a packet is ready or the input
/// ends. Subclasses implement read_more() (one message or batch; false at the end).
class PacketizedSource : public EventSource {
 public:
  std::optional<StereoEventPacket> next() final {
    while (!pk_->ready()) {
      if (!read_more()) {
        pk_->finish();
        break;
      }
    }
    return pk_->next();
  }
  [[nodiscard]] SourceInfo info() const override { return info_; }
  [[nodiscard]] SourceStats stats() const override { return pk_->stats(); }

 protected:
  /// Reads the next message or batch into pk_; false at the end of the input.
  virtual bool read_more() = 0;
  std::unique_ptr<Packetizer> pk_;
  SourceInfo info_;
};

}  // namespace aquaev::io::detail
