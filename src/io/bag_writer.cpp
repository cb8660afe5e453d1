/// io::BagWriter: rosbag::Bag writes the file (chunks, connection records, index); the message
/// bytes are serialised by hand (ros_messages.cpp) and handed over as a raw message whose type,
/// md5 and definition come with it, so no generated message headers are needed.

#include "aquaev/io/bag_writer.hpp"

#include "aquaev/core/error.hpp"

#if AQUAEV_HAVE_ROSBAG

#include <cstring>
#include <map>

#include <fmt/format.h>
#include <rosbag/bag.h>

#include "aquaev/io/ros_messages.hpp"

namespace aquaev::io {
namespace {
/// Already serialised bytes plus the type they claim.
struct RawMessage {
  const rosmsg::MessageType* type = nullptr;
  const std::vector<std::uint8_t>* bytes = nullptr;
};
}  // namespace
}  // namespace aquaev::io

namespace ros::message_traits {
template <>
struct MD5Sum<aquaev::io::RawMessage> {
  static const char* value() { return "*"; }
  static const char* value(const aquaev::io::RawMessage& m) { return m.type->md5.data(); }
};
template <>
struct DataType<aquaev::io::RawMessage> {
  static const char* value() { return "*"; }
  static const char* value(const aquaev::io::RawMessage& m) { return m.type->name.data(); }
};
template <>
struct Definition<aquaev::io::RawMessage> {
  static const char* value() { return ""; }
  static const char* value(const aquaev::io::RawMessage& m) { return m.type->definition.data(); }
};
}  // namespace ros::message_traits

namespace ros::serialization {
template <>
struct Serializer<aquaev::io::RawMessage> {
  template <typename Stream>
  inline static void write(Stream& stream, const aquaev::io::RawMessage& m) {
    if (!m.bytes->empty())
      std::memcpy(stream.advance(m.bytes->size()), m.bytes->data(), m.bytes->size());
  }
  inline static uint32_t serializedLength(const aquaev::io::RawMessage& m) {
    return static_cast<uint32_t>(m.bytes->size());
  }
};
}  // namespace ros::serialization

namespace aquaev::io {

struct BagWriter::Impl {
  std::string path;
  rosbag::Bag bag;
  bool open = false;
  std::vector<std::uint8_t> buf;
  std::map<std::string, std::uint32_t> seq;  // header.seq per topic

  void write(const std::string& topic, TimeNs t, const rosmsg::MessageType& type) {
    if (!open) throw InputError(fmt::format("{}: bag is closed", path));
    std::uint32_t sec = 0, nsec = 0;
    rosmsg::split_time(t, sec, nsec);
    const ros::Time time(sec, nsec);
    if (time < ros::TIME_MIN) {
      throw InputError(
          fmt::format("{}: message time {} ns is before the earliest ROS time", path, t));
    }
    try {
      bag.write(topic, time, RawMessage{&type, &buf});
    } catch (const std::exception& e) {
      throw InputError(fmt::format("{}: cannot write topic {}: {}", path, topic, e.what()));
    }
  }
  std::uint32_t next_seq(const std::string& topic) { return seq[topic]++; }
};

BagWriter::BagWriter(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  try {
    impl_->bag.open(path, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: cannot create bag: {}", path, e.what()));
  }
  impl_->open = true;
}

BagWriter::~BagWriter() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw
  }
}

void BagWriter::write_events(const std::string& topic, TimeNs stamp_ns, const EventArray& events,
                             int width, int height) {
  rosmsg::serialize_event_array(impl_->buf, impl_->next_seq(topic), stamp_ns, "", events, width,
                                height);
  impl_->write(topic, stamp_ns, rosmsg::dvs_event_array_type());
}

void BagWriter::write_imu(const std::string& topic, const ImuSample& s) {
  rosmsg::serialize_imu(impl_->buf, impl_->next_seq(topic), "imu", s);
  impl_->write(topic, s.t_ns, rosmsg::imu_type());
}

void BagWriter::write_pose(const std::string& topic, const PoseStamped& p,
                           const std::string& frame_id) {
  rosmsg::serialize_pose_stamped(impl_->buf, impl_->next_seq(topic), frame_id, p);
  impl_->write(topic, p.t_ns, rosmsg::pose_stamped_type());
}

void BagWriter::close() {
  if (!impl_ || !impl_->open) return;
  impl_->open = false;
  try {
    impl_->bag.close();
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: cannot close bag: {}", impl_->path, e.what()));
  }
}

bool bag_support_available() { return true; }

}  // namespace aquaev::io

#else  // built without rosbag

namespace aquaev::io {

struct BagWriter::Impl {};

BagWriter::BagWriter(const std::string& path) {
  throw InputError(path + ": cannot write a bag: AquaEV was built without rosbag support");
}
BagWriter::~BagWriter() = default;
void BagWriter::write_events(const std::string&, TimeNs, const EventArray&, int, int) {}
void BagWriter::write_imu(const std::string&, const ImuSample&) {}
void BagWriter::write_pose(const std::string&, const PoseStamped&, const std::string&) {}
void BagWriter::close() {}
bool bag_support_available() { return false; }

}  // namespace aquaev::io

#endif
