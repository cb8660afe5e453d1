#pragma once
/// \file ROS1 message (de)serialisation written by hand: no ROS headers, no generated classes.
/// Every decoder reads straight from the serialised bytes, checks every length against the buffer
/// and throws InputError on truncated or malformed input (these functions are what the fuzzer
/// drives). Layouts: ROS1 serialisation is little-endian; `time` = uint32 sec + uint32 nsec;
/// strings and variable arrays carry a uint32 length prefix; fixed arrays carry none.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/io/prophesee.hpp"

namespace aquaev::io::rosmsg {

/// A message type's name, MD5 sum and full definition text (as in a bag's connection header).
struct MessageType {
  std::string_view name;
  std::string_view md5;
  std::string_view definition;
};

const MessageType& dvs_event_array_type();        ///< dvs_msgs/EventArray
const MessageType& prophesee_event_array_type();  ///< prophesee_event_msgs/EventArray
const MessageType& event_packet_type();           ///< event_camera_msgs/EventPacket
const MessageType& imu_type();                    ///< sensor_msgs/Imu
const MessageType& pose_stamped_type();           ///< geometry_msgs/PoseStamped
const MessageType& transform_stamped_type();      ///< geometry_msgs/TransformStamped
const MessageType& odometry_type();               ///< nav_msgs/Odometry

/// What a topic's messages are to the reader.
enum class Kind {
  kUnknown,
  kEventArray,
  kEventPacket,
  kImu,
  kPoseStamped,
  kTransformStamped,
  kOdometry
};

/// The kind of a message type; kUnknown when the name is unknown or the md5 does not match the
/// layout this reader decodes (md5 "" or "*" is not checked).
Kind kind_of(std::string_view type_name, std::string_view md5);
/// True for the kinds that carry events.
inline bool is_event_kind(Kind k) { return k == Kind::kEventArray || k == Kind::kEventPacket; }
/// True for the kinds that carry a pose (ground truth candidates).
inline bool is_pose_kind(Kind k) {
  return k == Kind::kPoseStamped || k == Kind::kTransformStamped || k == Kind::kOdometry;
}

/// std_msgs/Header.
struct Header {
  std::uint32_t seq = 0;
  TimeNs stamp_ns = 0;
  std::string frame_id;
};

/// Fields of dvs_msgs/EventArray (and prophesee_event_msgs/EventArray) other than the events.
struct EventArrayInfo {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::uint32_t count = 0;  ///< events in the message
};

/// Decodes a dvs_msgs/EventArray and appends its events to `out` (in message order).
EventArrayInfo decode_event_array(std::span<const std::uint8_t> msg, EventArray& out);

/// event_camera_msgs/EventPacket; `events` points into the decoded buffer.
struct EventPacket {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::uint64_t seq = 0, time_base = 0;
  std::string encoding;
  bool is_bigendian = false;
  std::span<const std::uint8_t> events;
};
/// Parses an EventPacket message (the payload stays in `msg`).
EventPacket parse_event_packet(std::span<const std::uint8_t> msg);

/// Counters of one decoder (aquaev/io/prophesee.hpp).
using DecodeCounts = io::DecodeCounts;

/// Decodes the payload of EventPacket messages of one topic into events with absolute times.
/// Holds the state that evt3 carries across packets (time high bits, rollover, y, vector base).
/// Encodings: "evt3" (Prophesee EVT 3.0, 16-bit words, the decoder shared with RAW files), "mono"
/// (64-bit words: 32-bit time offset from time_base [ns], 16-bit x, 15-bit y, polarity in the top
/// bit), "libcaer" (libcaer polarity events: uint32 data with pol bit 1, y bits 2-16, x bits 17-31,
/// then int32 time [us] since time_base, with 2^31 us rollover inside a packet) and "libcaer_cmp"
/// (16-bit words: TIME_HIGH, TIME_LOW, ADDR_X, ADDR_Y+pol, VECT_BASE_Y+pol, VECT_8; time
/// (high<<12|low) [us] after time_base, reset per packet).
/// evt3 sensor time [us] is mapped to ROS time by the first packet that has a valid time:
/// t = header.stamp(first) + (sensor_t - sensor_t(first)), so times stay monotonic.
class PacketDecoder {
 public:
  /// Appends the packet's CD events to `out`; events outside width x height are dropped and
  /// counted when the size is known (non-zero) and `drop_out_of_bounds`.
  /// Throws InputError for an unknown encoding or big-endian payloads.
  void decode(const EventPacket& packet, EventArray& out, bool drop_out_of_bounds = true);
  [[nodiscard]] const DecodeCounts& counts() const { return counts_; }
  /// evt3: the ROS time minus the sensor time of the mapping above (0 until it is set), so
  /// sensor time = event time - this.
  [[nodiscard]] std::int64_t evt3_time_offset_ns() const { return evt3_.offset_ns(); }

 private:
  void decode_evt3(const EventPacket& p, EventArray& out, bool drop);
  void decode_mono(const EventPacket& p, EventArray& out, bool drop);
  void decode_libcaer(const EventPacket& p, EventArray& out, bool drop);
  void decode_libcaer_cmp(const EventPacket& p, EventArray& out, bool drop);

  DecodeCounts counts_;
  prophesee::Evt3Decoder evt3_;  // the state evt3 carries across the packets of one topic
};

/// Decodes sensor_msgs/Imu (stamp, angular_velocity -> gyro, linear_acceleration -> acc).
ImuSample decode_imu(std::span<const std::uint8_t> msg);
/// Decodes geometry_msgs/PoseStamped into T_w_b.
PoseStamped decode_pose_stamped(std::span<const std::uint8_t> msg);
/// Decodes geometry_msgs/TransformStamped into T_w_b (translation/rotation).
PoseStamped decode_transform_stamped(std::span<const std::uint8_t> msg);
/// Decodes nav_msgs/Odometry's pose into T_w_b.
PoseStamped decode_odometry(std::span<const std::uint8_t> msg);

/// Serialises a dvs_msgs/EventArray (header.seq = seq, header.stamp = stamp_ns) into `out`.
void serialize_event_array(std::vector<std::uint8_t>& out, std::uint32_t seq, TimeNs stamp_ns,
                           std::string_view frame_id, const EventArray& events, int width,
                           int height);
/// Serialises a sensor_msgs/Imu (orientation unknown: orientation_covariance[0] = -1).
void serialize_imu(std::vector<std::uint8_t>& out, std::uint32_t seq, std::string_view frame_id,
                   const ImuSample& s);
/// Serialises a geometry_msgs/PoseStamped.
void serialize_pose_stamped(std::vector<std::uint8_t>& out, std::uint32_t seq,
                            std::string_view frame_id, const PoseStamped& p);
/// Serialises an event_camera_msgs/EventPacket (tests and tools).
void serialize_event_packet(std::vector<std::uint8_t>& out, const EventPacket& p);

/// ROS time (sec, nsec) of a non-negative nanosecond stamp; throws InputError when negative or
/// beyond uint32 seconds.
void split_time(TimeNs t_ns, std::uint32_t& sec, std::uint32_t& nsec);

}  // namespace aquaev::io::rosmsg
