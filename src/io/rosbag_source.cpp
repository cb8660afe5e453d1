/// ROS1 bags through our own streaming reader (bag_reader.hpp): chunks are decompressed one at a
/// time as playback reaches them, so memory does not grow with the bag's length (rosbag_storage
/// builds a per-message index in Bag::open, ~70 B per message). Message bytes are decoded in place
/// by hand (aquaev/io/ros_messages.hpp), so no generated message headers are needed. Topic
/// selection, decoding and packetizing are shared with rosbag2 (topic_source.hpp).

#include <filesystem>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/bag_reader.hpp"

#include "sources.hpp"
#include "topic_source.hpp"

namespace aquaev::io::detail {

namespace {

void require_file(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw InputError(fmt::format("{}: no such bag file", path));
  }
}

/// A ROS1 bag as a MessageStream: topics from its connections (a topic may have several).
class BagStream final : public MessageStream {
 public:
  explicit BagStream(const std::string& path) : BagStream(std::make_unique<BagReader>(path)) {}
  explicit BagStream(std::unique_ptr<BagReader> bag) : bag_(std::move(bag)) {
    for (const auto& [id, c] : bag_->connections()) {
      TopicInfo& t = topics_[c.topic];
      if (t.conns.empty()) {
        t.type = c.type;
        t.md5 = c.md5;
        t.kind = rosmsg::kind_of(c.type, c.md5);
      }
      t.conns.push_back(id);
      t.messages += c.messages;
    }
  }
  [[nodiscard]] const TopicMap& topics() const override { return topics_; }
  [[nodiscard]] TimeNs begin_ns() const override { return bag_->begin_ns(); }
  [[nodiscard]] TimeNs end_ns() const override { return bag_->end_ns(); }
  void select(const std::vector<std::uint32_t>& conns) override { bag_->select(conns); }
  bool next(StreamMessage& m) override {
    BagMessage b;
    if (!bag_->next(b)) return false;  // throws InputError naming the file
    m.conn = b.conn;
    m.t_ns = b.t_ns;
    m.data = b.data;
    return true;
  }
  [[nodiscard]] RecoveryReport recovery() const override { return bag_->recovery(); }
  [[nodiscard]] std::unique_ptr<MessageStream> reopen() const override {
    return std::make_unique<BagStream>(bag_->clone());
  }

 private:
  std::unique_ptr<BagReader> bag_;
  TopicMap topics_;
};

}  // namespace

std::unique_ptr<EventSource> open_rosbag(const std::string& path, const SourceOptions& options) {
  require_file(path);
  return open_topic_source(std::make_unique<BagStream>(path), ros1_codec(), path, "rosbag",
                           options);
}

InputSummary inspect_rosbag(const std::string& path) {
  require_file(path);
  BagStream bag(path);
  return inspect_topics(bag, ros1_codec(), path, "rosbag", std::filesystem::file_size(path));
}

}  // namespace aquaev::io::detail
