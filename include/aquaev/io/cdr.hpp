#pragma once
/// \file ROS2 message (de)serialisation in CDR, written by hand: no ROS2, no generated classes.
/// A ROS2 message as rosbag2 stores it is a 4-byte encapsulation header (0x00 0x01 = CDR little
/// endian, then two option bytes) followed by the fields in order; every primitive is aligned to
/// its own size (8 at most) counted from the end of that header; strings are a uint32 length that
/// includes the terminating NUL, then the bytes and the NUL; sequences are a uint32 count, then
/// the elements; fixed arrays have no count. builtin_interfaces/Time is int32 sec + uint32
/// nanosec; std_msgs/Header is a Time and a string (no seq).
/// Every decoder checks every length against the buffer and throws InputError on truncated or
/// malformed input (these functions are what fuzz_cdr drives). The decoded structs are the ROS1
/// ones (aquaev/io/ros_messages.hpp), so the EventPacket payload decoders serve both.

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/io/ros_messages.hpp"

namespace aquaev::io::cdr {

/// The kind of a ROS2 type name ("event_camera_msgs/msg/EventPacket", "dvs_msgs/msg/EventArray",
/// "prophesee_event_msgs/msg/EventArray", "sensor_msgs/msg/Imu", "geometry_msgs/msg/PoseStamped",
/// "geometry_msgs/msg/TransformStamped", "nav_msgs/msg/Odometry"); kUnknown otherwise.
rosmsg::Kind kind_of(std::string_view ros2_type);

/// Decodes a dvs_msgs/msg/EventArray (or prophesee_event_msgs/msg/EventArray) and appends its
/// events to `out` (header.seq is 0: ROS2 headers have none).
rosmsg::EventArrayInfo decode_event_array(std::span<const std::uint8_t> msg, EventArray& out);
/// Parses an event_camera_msgs/msg/EventPacket (`events` points into `msg`).
rosmsg::EventPacket parse_event_packet(std::span<const std::uint8_t> msg);
/// Decodes sensor_msgs/msg/Imu (stamp, angular_velocity -> gyro, linear_acceleration -> acc).
ImuSample decode_imu(std::span<const std::uint8_t> msg);
/// Decodes geometry_msgs/msg/PoseStamped into T_w_b.
PoseStamped decode_pose_stamped(std::span<const std::uint8_t> msg);
/// Decodes geometry_msgs/msg/TransformStamped into T_w_b (translation, rotation).
PoseStamped decode_transform_stamped(std::span<const std::uint8_t> msg);
/// Decodes nav_msgs/msg/Odometry's pose into T_w_b.
PoseStamped decode_odometry(std::span<const std::uint8_t> msg);

/// Serialises (CDR little endian, with the encapsulation header) into `out` (replacing it).
void serialize_event_packet(std::vector<std::uint8_t>& out, const rosmsg::EventPacket& p);
void serialize_event_array(std::vector<std::uint8_t>& out, TimeNs stamp_ns,
                           std::string_view frame_id, const EventArray& events, int width,
                           int height);
void serialize_imu(std::vector<std::uint8_t>& out, std::string_view frame_id, const ImuSample& s);
void serialize_pose_stamped(std::vector<std::uint8_t>& out, std::string_view frame_id,
                            const PoseStamped& p);

}  // namespace aquaev::io::cdr
