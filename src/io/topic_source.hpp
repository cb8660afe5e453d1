#pragma once
/// \file Internal: the EventSource and the inspect summary of any recording made of topics (a ROS1
/// bag, a rosbag2 folder): topic selection (left / right / IMU / ground truth), decoding by
/// message kind and serialisation (ROS1 or CDR), the Packetizer. The readers only list topics and
/// hand out messages (MessageStream); decoding and packetizing is RosStream's (ros_stream.hpp),
/// the path the live ROS node takes too.

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"
#include "aquaev/io/recovery.hpp"
#include "aquaev/io/ros_messages.hpp"
#include "aquaev/io/ros_stream.hpp"

namespace aquaev::io::detail {

/// A topic: its type, the kind this reader decodes it as, and the connection ids that carry it.
struct TopicInfo {
  std::string type, md5;
  rosmsg::Kind kind = rosmsg::Kind::kUnknown;
  std::vector<std::uint32_t> conns;
  std::uint64_t messages = 0;
};
using TopicMap = std::map<std::string, TopicInfo>;

/// One message of a MessageStream (data valid until the next next()).
struct StreamMessage {
  std::uint32_t conn = 0;
  TimeNs t_ns = 0;
  std::span<const std::uint8_t> data;
};

/// A recording read message by message, in time order.
class MessageStream {
 public:
  virtual ~MessageStream() = default;
  [[nodiscard]] virtual const TopicMap& topics() const = 0;
  [[nodiscard]] virtual TimeNs begin_ns() const = 0;
  [[nodiscard]] virtual TimeNs end_ns() const = 0;
  virtual void select(const std::vector<std::uint32_t>& conns) = 0;
  virtual bool next(StreamMessage& m) = 0;
  [[nodiscard]] virtual RecoveryReport recovery() const = 0;
  /// A fresh reader of the same recording (to peek at the first messages before playback).
  [[nodiscard]] virtual std::unique_ptr<MessageStream> reopen() const = 0;
};

/// An EventSource over a stream; `format` ("rosbag", "rosbag2") names it in info() and messages.
std::unique_ptr<EventSource> open_topic_source(std::unique_ptr<MessageStream> stream,
                                               const MessageCodec& codec, const std::string& path,
                                               const std::string& format,
                                               const SourceOptions& options);

/// Reads the whole stream once and summarises it (every message decoded).
InputSummary inspect_topics(MessageStream& stream, const MessageCodec& codec,
                            const std::string& path, const std::string& format,
                            std::uint64_t file_bytes);

/// Copies a reader's report into the summary's warnings / the source's warnings.
std::vector<std::string> recovery_warnings(const RecoveryReport& r);

}  // namespace aquaev::io::detail
