/// rosbag2 (MCAP or SQLite storage, CDR messages) behind the same EventSource as ROS1 bags: the
/// reader (rosbag2_reader.hpp) hands out CDR bytes, topic_source.hpp selects, decodes (cdr.hpp)
/// and packetizes them exactly as it does for ROS1.

#include <filesystem>

#include "aquaev/io/cdr.hpp"
#include "aquaev/io/rosbag2_reader.hpp"

#include "sources.hpp"
#include "topic_source.hpp"

namespace aquaev::io::detail {

namespace {

class Rosbag2Stream final : public MessageStream {
 public:
  explicit Rosbag2Stream(const std::string& path)
      : Rosbag2Stream(std::make_unique<Rosbag2Reader>(path)) {}
  explicit Rosbag2Stream(std::unique_ptr<Rosbag2Reader> bag) : bag_(std::move(bag)) {
    const auto& topics = bag_->topics();
    for (std::size_t i = 0; i < topics.size(); ++i) {
      TopicInfo& t = topics_[topics[i].name];
      t.type = topics[i].type;
      t.kind =
          topics[i].serialization_format == "cdr" ? cdr::kind_of(t.type) : rosmsg::Kind::kUnknown;
      t.conns.push_back(static_cast<std::uint32_t>(i));
      t.messages = topics[i].messages;
    }
  }
  [[nodiscard]] const TopicMap& topics() const override { return topics_; }
  [[nodiscard]] TimeNs begin_ns() const override { return bag_->begin_ns(); }
  [[nodiscard]] TimeNs end_ns() const override { return bag_->end_ns(); }
  void select(const std::vector<std::uint32_t>& conns) override { bag_->select(conns); }
  bool next(StreamMessage& m) override {
    Rosbag2Message r;
    if (!bag_->next(r)) return false;
    m.conn = r.topic;
    m.t_ns = r.t_ns;
    m.data = r.data;
    return true;
  }
  [[nodiscard]] RecoveryReport recovery() const override { return bag_->recovery(); }
  [[nodiscard]] std::unique_ptr<MessageStream> reopen() const override {
    return std::make_unique<Rosbag2Stream>(bag_->clone());
  }
  [[nodiscard]] const Rosbag2Reader& reader() const { return *bag_; }

 private:
  std::unique_ptr<Rosbag2Reader> bag_;
  TopicMap topics_;
};

}  // namespace

std::unique_ptr<EventSource> open_rosbag2(const std::string& path, const SourceOptions& options) {
  return open_topic_source(std::make_unique<Rosbag2Stream>(path), cdr_codec(), path, "rosbag2",
                           options);
}

InputSummary inspect_rosbag2(const std::string& path) {
  Rosbag2Stream bag(path);
  std::uint64_t bytes = 0;
  for (const auto& f : bag.reader().files()) {
    std::error_code ec;
    const auto n = std::filesystem::file_size(f, ec);
    if (!ec) bytes += n;
  }
  InputSummary s = inspect_topics(bag, cdr_codec(), path, "rosbag2", bytes);
  s.storage = bag.reader().storage();
  return s;
}

}  // namespace aquaev::io::detail
