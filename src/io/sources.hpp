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

std::unique_ptr<EventSource> open_ecd(const std::string& path, const SourceOptions& options);
InputSummary inspect_ecd(const std::string& path);

std::unique_ptr<EventSource> open_hdf5(const std::string& path, const SourceOptions& options);
InputSummary inspect_hdf5(const std::string& path);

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
