#include "aquaev/io/ros_stream.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/cdr.hpp"

#include "sources.hpp"

namespace aquaev::io {

using rosmsg::Kind;

namespace {
/// ROS1 header.seq: the first field of every message type decoded here (little-endian uint32).
std::uint32_t leading_seq(std::span<const std::uint8_t> m) {
  return static_cast<std::uint32_t>(m[0]) | static_cast<std::uint32_t>(m[1]) << 8 |
         static_cast<std::uint32_t>(m[2]) << 16 | static_cast<std::uint32_t>(m[3]) << 24;
}
std::uint32_t no_seq(std::span<const std::uint8_t> /*m*/) { return 0; }
}  // namespace

const MessageCodec& ros1_codec() {
  static const MessageCodec c{&rosmsg::decode_event_array,
                              &rosmsg::parse_event_packet,
                              &rosmsg::decode_imu,
                              &rosmsg::decode_pose_stamped,
                              &rosmsg::decode_transform_stamped,
                              &rosmsg::decode_odometry,
                              &leading_seq};
  return c;
}
const MessageCodec& cdr_codec() {
  static const MessageCodec c{&cdr::decode_event_array,
                              &cdr::parse_event_packet,
                              &cdr::decode_imu,
                              &cdr::decode_pose_stamped,
                              &cdr::decode_transform_stamped,
                              &cdr::decode_odometry,
                              &no_seq};
  return c;
}

EventMessageInfo EventDecoder::decode(std::span<const std::uint8_t> message, EventArray& out,
                                      bool drop_out_of_bounds) {
  EventMessageInfo info;
  if (kind_ == Kind::kEventArray) {
    const std::size_t from = out.size();
    const auto a = codec_->event_array(message, out);
    info.header = a.header;
    info.width = a.width;
    info.height = a.height;
    if (drop_out_of_bounds)
      info.out_of_bounds = detail::drop_out_of_bounds(out, from, a.width, a.height);
  } else if (kind_ == Kind::kEventPacket) {
    const auto p = codec_->event_packet(message);
    info.header = p.header;
    info.width = p.width;
    info.height = p.height;
    info.encoding = p.encoding;
    const std::uint64_t before = packet_.counts().out_of_bounds;
    packet_.decode(p, out, drop_out_of_bounds);
    info.out_of_bounds = packet_.counts().out_of_bounds - before;
  } else {
    throw InputError("not an event message type");
  }
  return info;
}

const char* to_string(StreamRole role) {
  switch (role) {
    case StreamRole::kLeft:
      return "left events";
    case StreamRole::kRight:
      return "right events";
    case StreamRole::kImu:
      return "IMU";
    case StreamRole::kGroundTruth:
      return "ground truth";
  }
  return "unknown";
}

RosStream::RosStream(StreamRole role, Kind kind, const MessageCodec& codec)
    : role_(role), kind_(kind), codec_(&codec), events_(kind, codec) {
  const bool fits = role == StreamRole::kImu           ? kind == Kind::kImu
                    : role == StreamRole::kGroundTruth ? rosmsg::is_pose_kind(kind)
                                                       : rosmsg::is_event_kind(kind);
  if (!fits) throw InputError(fmt::format("not a type the reader decodes as {}", to_string(role)));
}

StreamPush RosStream::push(std::span<const std::uint8_t> message, Packetizer& pk,
                           bool drop_out_of_bounds) {
  pk.count_message();
  StreamPush r;
  switch (role_) {
    case StreamRole::kLeft:
    case StreamRole::kRight: {
      scratch_.clear();
      const EventMessageInfo info = events_.decode(message, scratch_, drop_out_of_bounds);
      r.seq = info.header.seq;
      r.width = info.width;
      r.height = info.height;
      r.out_of_bounds = info.out_of_bounds;
      pk.count_out_of_bounds(info.out_of_bounds);
      if (scratch_.empty()) pk.count_empty_message();
      r.events = scratch_.size();
      for (const Event& e : scratch_) r.t_last_ns = std::max(r.t_last_ns, e.t_ns);
      pk.add_events(role_ == StreamRole::kLeft ? 0 : 1, scratch_);
      if (role_ == StreamRole::kLeft) pk.end_left_message();
      break;
    }
    case StreamRole::kImu:
      pk.add_imu(codec_->imu(message));  // throws when shorter than a Header
      r.seq = codec_->header_seq(message);
      break;
    case StreamRole::kGroundTruth:
      pk.add_pose(codec_->pose(kind_, message));
      r.seq = codec_->header_seq(message);
      break;
  }
  return r;
}

}  // namespace aquaev::io
