#pragma once
/// \file From serialised ROS messages to packets: one topic's messages decoded (by the hand-written
/// decoders of ros_messages.hpp for ROS1, cdr.hpp for ROS2) and pushed into a Packetizer. The one
/// path shared by the bag sources (a ROS1 bag or a rosbag2 recording read offline) and the live
/// ROS node (the same bytes arriving over a subscription), so a bag played live and the same bag
/// read offline give the same packets.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "aquaev/core/types.hpp"
#include "aquaev/io/packetizer.hpp"
#include "aquaev/io/ros_messages.hpp"

namespace aquaev::io {

/// The decoders of one serialisation (ROS1 or CDR), by message kind.
struct MessageCodec {
  rosmsg::EventArrayInfo (*event_array)(std::span<const std::uint8_t>, EventArray&);
  rosmsg::EventPacket (*event_packet)(std::span<const std::uint8_t>);
  ImuSample (*imu)(std::span<const std::uint8_t>);
  PoseStamped (*pose_stamped)(std::span<const std::uint8_t>);
  PoseStamped (*transform_stamped)(std::span<const std::uint8_t>);
  PoseStamped (*odometry)(std::span<const std::uint8_t>);
  /// header.seq of a message (ROS1: the leading uint32 of every decoded type; CDR: 0, ROS2
  /// headers have none). Called after a decoder accepted the message.
  std::uint32_t (*header_seq)(std::span<const std::uint8_t>);
  /// The pose of a message of a pose kind.
  [[nodiscard]] PoseStamped pose(rosmsg::Kind k, std::span<const std::uint8_t> m) const {
    return k == rosmsg::Kind::kPoseStamped        ? pose_stamped(m)
           : k == rosmsg::Kind::kTransformStamped ? transform_stamped(m)
                                                  : odometry(m);
  }
};
/// ROS1 serialisation (aquaev/io/ros_messages.hpp).
const MessageCodec& ros1_codec();
/// ROS2 CDR serialisation (aquaev/io/cdr.hpp).
const MessageCodec& cdr_codec();

/// What one event message held besides its events.
struct EventMessageInfo {
  rosmsg::Header header;
  std::uint32_t width = 0, height = 0;  ///< sensor size the message states (0 = unknown)
  std::uint64_t out_of_bounds = 0;      ///< events outside width x height (dropped when asked)
  std::string encoding;                 ///< EventPacket encoding ("" for EventArray)
};

/// Decodes the event messages of one topic, dvs_msgs / prophesee_event_msgs EventArray or
/// event_camera_msgs EventPacket (every encoding); holds the state EVT 3.0 carries across packets.
class EventDecoder {
 public:
  explicit EventDecoder(rosmsg::Kind kind = rosmsg::Kind::kUnknown,
                        const MessageCodec& codec = ros1_codec())
      : kind_(kind), codec_(&codec) {}
  /// Appends the message's events to `out`; with drop_out_of_bounds, events outside the stated
  /// sensor size are removed and counted. Throws InputError on malformed bytes.
  EventMessageInfo decode(std::span<const std::uint8_t> message, EventArray& out,
                          bool drop_out_of_bounds);
  [[nodiscard]] rosmsg::Kind kind() const { return kind_; }
  /// Counters of the EventPacket decoder (triggers, words before the first time, ...).
  [[nodiscard]] const rosmsg::DecodeCounts& packet_counts() const { return packet_.counts(); }

 private:
  rosmsg::Kind kind_;
  const MessageCodec* codec_;
  rosmsg::PacketDecoder packet_;
};

/// The role a topic plays in the input.
enum class StreamRole { kLeft, kRight, kImu, kGroundTruth };

/// What one message added to the packetizer.
struct StreamPush {
  std::size_t events = 0;  ///< events handed to the packetizer (after the out-of-bounds drop)
  TimeNs t_last_ns = 0;    ///< the latest of them (when events > 0)
  std::uint64_t out_of_bounds = 0;      ///< events dropped outside the stated sensor size
  std::uint32_t seq = 0;                ///< header.seq (ROS1; 0 for ROS2, which has none)
  std::uint32_t width = 0, height = 0;  ///< event messages: the stated sensor size
};

/// One topic of the input: decodes its serialised messages and pushes them into a Packetizer
/// (events of the left or right camera, IMU samples or ground-truth poses), counting messages,
/// empty messages and dropped out-of-bounds events there.
class RosStream {
 public:
  /// `kind` from rosmsg::kind_of(type, md5) (ROS1) or cdr::kind_of(type) (ROS2); InputError when
  /// it does not fit the role.
  RosStream(StreamRole role, rosmsg::Kind kind, const MessageCodec& codec = ros1_codec());
  /// Decodes one message and pushes it. Throws InputError on malformed bytes.
  StreamPush push(std::span<const std::uint8_t> message, Packetizer& pk, bool drop_out_of_bounds);
  [[nodiscard]] StreamRole role() const { return role_; }
  [[nodiscard]] rosmsg::Kind kind() const { return kind_; }

 private:
  StreamRole role_;
  rosmsg::Kind kind_;
  const MessageCodec* codec_;
  EventDecoder events_;
  EventArray scratch_;
};

/// Name of a role for messages ("left events", "right events", "IMU", "ground truth").
const char* to_string(StreamRole role);

}  // namespace aquaev::io
