/// rosbag2 folders written by hand: MCAP records as the specification lays them out
/// (https://mcap.dev/spec) or rosbag2's SQLite tables, and metadata.yaml.

#include "aquaev/io/rosbag2_writer.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/cdr.hpp"

#include "decompress.hpp"

#if AQUAEV_IO_SQLITE
#include <sqlite3.h>
#endif

namespace aquaev::io {

namespace fs = std::filesystem;

namespace {

/// ROS2 .msg definitions (ros2msg, dependencies after "=====" lines, as rosbag2 stores them).
std::string definition_of(std::string_view type) {
  constexpr std::string_view kSep =
      "\n================================================================================\n";
  const std::string header =
      std::string(kSep) + "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id" +
      std::string(kSep) + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec";
  if (type == "event_camera_msgs/msg/EventPacket")
    return "std_msgs/Header header\nuint32 height\nuint32 width\nuint64 seq\nuint64 time_base\n"
           "string encoding\nbool is_bigendian\nuint8[] events" +
           header;
  if (type == "dvs_msgs/msg/EventArray")
    return "std_msgs/Header header\nuint32 height\nuint32 width\nEvent[] events" + header +
           std::string(kSep) +
           "MSG: dvs_msgs/Event\nuint16 x\nuint16 y\nbuiltin_interfaces/Time ts\nbool polarity";
  if (type == "sensor_msgs/msg/Imu")
    return "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] "
           "orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\nfloat64[9] "
           "angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\nfloat64[9] "
           "linear_acceleration_covariance" +
           header;
  if (type == "geometry_msgs/msg/PoseStamped")
    return "std_msgs/Header header\ngeometry_msgs/Pose pose" + header;
  return "";
}

/// Little-endian MCAP field serialisation.
class Buf {
 public:
  std::vector<std::uint8_t> b;
  void raw(const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t old = b.size();
    b.resize(old + n);
    std::memcpy(b.data() + old, p, n);
  }
  template <class T>
  void put(T v) {
    raw(&v, sizeof v);
  }
  void str(std::string_view s) {
    put(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  /// A record <opcode><u64 length><content> appended to this buffer.
  void record(std::uint8_t op, const Buf& content) {
    put(op);
    put(static_cast<std::uint64_t>(content.b.size()));
    raw(content.b.data(), content.b.size());
  }
};

struct Topic {
  std::uint16_t id = 0;
  std::string name, type;
  std::uint64_t messages = 0;
};

}  // namespace

struct Rosbag2Writer::Impl {
  Rosbag2WriterOptions opt;
  fs::path folder;
  std::string file;
  std::map<std::string, Topic> topics;
  std::uint64_t messages = 0;
  TimeNs t_min = 0, t_max = 0;
  bool closed = false;
  std::vector<std::uint8_t> scratch, packed;

  // MCAP
  std::ofstream out;
  std::uint64_t pos = 0;
  Buf chunk;
  TimeNs chunk_start = 0, chunk_end = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index;
  Buf schemas_and_channels, chunk_indexes;
  std::uint32_t chunk_count = 0;
#if AQUAEV_IO_SQLITE
  sqlite3* db = nullptr;
  sqlite3_stmt* insert_topic = nullptr;
  sqlite3_stmt* insert_message = nullptr;
#endif

  void write(const Buf& b) {
    out.write(reinterpret_cast<const char*>(b.b.data()), static_cast<std::streamsize>(b.b.size()));
    pos += b.b.size();
  }
  /// A data-section record: into the open chunk, or straight into the file.
  void data_record(std::uint8_t op, const Buf& content) {
    if (opt.chunk_bytes == 0) {
      Buf r;
      r.record(op, content);
      write(r);
    } else {
      chunk.record(op, content);
    }
  }

  void flush_chunk() {
    if (opt.chunk_bytes == 0 || chunk.b.empty()) return;
    const std::uint64_t start = pos;
    std::span<const std::uint8_t> records(chunk.b);
    if (!opt.chunk_compression.empty()) {
      detail::compress(opt.chunk_compression, chunk.b, packed);
      records = packed;
    }
    Buf c;
    c.put(static_cast<std::uint64_t>(chunk_start));
    c.put(static_cast<std::uint64_t>(chunk_end));
    c.put(static_cast<std::uint64_t>(chunk.b.size()));
    c.put(detail::crc32(chunk.b));
    c.str(opt.chunk_compression);
    c.put(static_cast<std::uint64_t>(records.size()));
    c.raw(records.data(), records.size());
    Buf r;
    r.record(0x06, c);
    write(r);
    const std::uint64_t chunk_length = pos - start;
    const std::uint64_t index_start = pos;
    Buf offsets;
    for (const auto& [ch, entries] : chunk_index) {
      offsets.put(ch);
      offsets.put(pos);
      Buf m;
      m.put(ch);
      m.put(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [t, off] : entries) {
        m.put(t);
        m.put(off);
      }
      Buf mr;
      mr.record(0x07, m);
      write(mr);
    }
    Buf ci;
    ci.put(static_cast<std::uint64_t>(chunk_start));
    ci.put(static_cast<std::uint64_t>(chunk_end));
    ci.put(start);
    ci.put(chunk_length);
    ci.put(static_cast<std::uint32_t>(offsets.b.size()));
    ci.raw(offsets.b.data(), offsets.b.size());
    ci.put(pos - index_start);
    ci.str(opt.chunk_compression);
    ci.put(static_cast<std::uint64_t>(records.size()));
    ci.put(static_cast<std::uint64_t>(chunk.b.size()));
    chunk_indexes.record(0x08, ci);
    ++chunk_count;
    chunk.b.clear();
    chunk_index.clear();
  }

  Topic& topic_of(const std::string& name, const std::string& type) {
    auto it = topics.find(name);
    if (it != topics.end()) {
      if (it->second.type != type)
        throw InputError(fmt::format("rosbag2 writer: topic {} has type {}, not {}", name,
                                     it->second.type, type));
      return it->second;
    }
    Topic t;
    t.id = static_cast<std::uint16_t>(topics.size() + 1);
    t.name = name;
    t.type = type;
    if (opt.storage == "mcap") {
      Buf s;
      s.put(t.id);
      s.str(type);
      s.str("ros2msg");
      s.str(definition_of(type));
      Buf c;
      c.put(t.id);
      c.put(t.id);  // schema id = channel id
      c.str(name);
      c.str("cdr");
      Buf meta;
      meta.str("offered_qos_profiles");
      meta.str("");
      c.put(static_cast<std::uint32_t>(meta.b.size()));
      c.raw(meta.b.data(), meta.b.size());
      data_record(0x03, s);
      data_record(0x04, c);
      schemas_and_channels.record(0x03, s);
      schemas_and_channels.record(0x04, c);
    } else {
#if AQUAEV_IO_SQLITE
      sqlite3_reset(insert_topic);
      sqlite3_bind_int64(insert_topic, 1, t.id);
      sqlite3_bind_text(insert_topic, 2, name.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(insert_topic, 3, type.c_str(), -1, SQLITE_TRANSIENT);
      if (sqlite3_step(insert_topic) != SQLITE_DONE)
        throw InputError(fmt::format("{}: {}", file, sqlite3_errmsg(db)));
#endif
    }
    return topics.emplace(name, std::move(t)).first->second;
  }

  void message(const std::string& name, const std::string& type, TimeNs t,
               std::span<const std::uint8_t> data) {
    if (closed) throw InputError("rosbag2 writer: already closed");
    Topic& tp = topic_of(name, type);
    if (!opt.message_compression.empty()) {
      detail::compress(opt.message_compression, data, packed);
      data = packed;
    }
    t_min = messages == 0 ? t : std::min(t_min, t);
    t_max = messages == 0 ? t : std::max(t_max, t);
    ++messages;
    ++tp.messages;
    if (opt.storage == "mcap") {
      if (opt.chunk_bytes > 0 && chunk_index.empty()) chunk_start = chunk_end = t;
      Buf m;
      m.put(tp.id);
      m.put(static_cast<std::uint32_t>(tp.messages));
      m.put(static_cast<std::uint64_t>(t));
      m.put(static_cast<std::uint64_t>(t));
      m.raw(data.data(), data.size());
      if (opt.chunk_bytes > 0) {
        chunk_start = std::min(chunk_start, t);
        chunk_end = std::max(chunk_end, t);
        chunk_index[tp.id].emplace_back(t, chunk.b.size());
      }
      data_record(0x05, m);
      if (opt.chunk_bytes > 0 && chunk.b.size() >= opt.chunk_bytes) flush_chunk();
    } else {
#if AQUAEV_IO_SQLITE
      sqlite3_reset(insert_message);
      sqlite3_bind_int64(insert_message, 1, tp.id);
      sqlite3_bind_int64(insert_message, 2, t);
      sqlite3_bind_blob(insert_message, 3, data.data(), static_cast<int>(data.size()),
                        SQLITE_STATIC);
      if (sqlite3_step(insert_message) != SQLITE_DONE)
        throw InputError(fmt::format("{}: {}", file, sqlite3_errmsg(db)));
#endif
    }
  }

  void finish_mcap() {
    flush_chunk();
    Buf de;
    de.put(std::uint32_t{0});
    Buf r;
    r.record(0x0F, de);
    write(r);
    std::uint64_t summary_start = 0;
    Buf summary;
    if (opt.summary) {
      summary_start = pos;
      summary.raw(schemas_and_channels.b.data(), schemas_and_channels.b.size());
      Buf st;
      st.put(messages);
      st.put(static_cast<std::uint16_t>(topics.size()));
      st.put(static_cast<std::uint32_t>(topics.size()));
      st.put(std::uint32_t{0});
      st.put(std::uint32_t{0});
      st.put(chunk_count);
      st.put(static_cast<std::uint64_t>(t_min));
      st.put(static_cast<std::uint64_t>(t_max));
      Buf counts;
      for (const auto& [name, t] : topics) {
        counts.put(t.id);
        counts.put(t.messages);
      }
      st.put(static_cast<std::uint32_t>(counts.b.size()));
      st.raw(counts.b.data(), counts.b.size());
      summary.record(0x0B, st);
      summary.raw(chunk_indexes.b.data(), chunk_indexes.b.size());
    }
    Buf footer;
    footer.put(std::uint8_t{0x02});
    footer.put(std::uint64_t{20});
    footer.put(summary_start);
    footer.put(std::uint64_t{0});
    Buf crc_input = summary;
    crc_input.raw(footer.b.data(), footer.b.size());
    footer.put(opt.summary ? detail::crc32(crc_input.b) : std::uint32_t{0});
    write(summary);
    write(footer);
    Buf magic;
    magic.raw("\x89MCAP0\r\n", 8);
    write(magic);
    out.close();
    if (!out) throw InputError(fmt::format("{}: write error", file));
  }

  void write_metadata() const {
    std::ofstream m(folder / "metadata.yaml");
    m << "rosbag2_bagfile_information:\n  version: 5\n";
    m << "  storage_identifier: " << opt.storage << "\n";
    m << fmt::format("  duration:\n    nanoseconds: {}\n", messages ? t_max - t_min : 0);
    m << fmt::format("  starting_time:\n    nanoseconds_since_epoch: {}\n", t_min);
    m << fmt::format("  message_count: {}\n  topics_with_message_count:\n", messages);
    for (const auto& [name, t] : topics) {
      m << fmt::format(
          "    - topic_metadata:\n        name: {}\n        type: {}\n        "
          "serialization_format: cdr\n        offered_qos_profiles: \"\"\n      message_count: "
          "{}\n",
          name, t.type, t.messages);
    }
    m << fmt::format("  compression_format: \"{}\"\n", opt.message_compression);
    m << fmt::format("  compression_mode: \"{}\"\n",
                     opt.message_compression.empty() ? "" : "MESSAGE");
    m << fmt::format("  relative_file_paths:\n    - {}\n", fs::path(file).filename().string());
    m << fmt::format(
        "  files:\n    - path: {}\n      starting_time:\n        nanoseconds_since_epoch: {}\n"
        "      duration:\n        nanoseconds: {}\n      message_count: {}\n",
        fs::path(file).filename().string(), t_min, messages ? t_max - t_min : 0, messages);
    if (!m) throw InputError(fmt::format("{}: cannot write metadata.yaml", folder.string()));
  }
};

Rosbag2Writer::Rosbag2Writer(const std::string& folder, Rosbag2WriterOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.opt = std::move(options);
  w.folder = folder;
  std::error_code ec;
  fs::create_directories(w.folder, ec);
  if (!fs::is_directory(w.folder))
    throw InputError(fmt::format("{}: cannot create the bag folder", folder));
  if (fs::exists(w.folder / "metadata.yaml"))
    throw InputError(fmt::format("{}: already holds a bag (metadata.yaml)", folder));
  const std::string name = w.folder.filename().empty() ? w.folder.parent_path().filename().string()
                                                       : w.folder.filename().string();
  if (w.opt.storage == "mcap") {
    w.file = (w.folder / (name + "_0.mcap")).string();
    w.out.open(w.file, std::ios::binary | std::ios::trunc);
    if (!w.out) throw InputError(fmt::format("{}: cannot create", w.file));
    Buf head;
    head.raw("\x89MCAP0\r\n", 8);
    Buf h;
    h.str("ros2");
    h.str("aquaev rosbag2 writer");
    head.record(0x01, h);
    w.write(head);
  } else if (w.opt.storage == "sqlite3") {
#if AQUAEV_IO_SQLITE
    w.file = (w.folder / (name + "_0.db3")).string();
    fs::remove(w.file, ec);
    if (sqlite3_open_v2(w.file.c_str(), &w.db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                        nullptr) != SQLITE_OK)
      throw InputError(fmt::format("{}: cannot create", w.file));
    const char* ddl =
        "PRAGMA journal_mode=MEMORY; PRAGMA synchronous=OFF;"
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY,ros_distro TEXT NOT NULL);"
        "INSERT INTO schema VALUES(3, 'aquaev');"
        "CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,"
        "serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL);"
        "CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,"
        "timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
        "CREATE INDEX timestamp_idx ON messages (timestamp ASC);"
        "BEGIN TRANSACTION;";
    if (sqlite3_exec(w.db, ddl, nullptr, nullptr, nullptr) != SQLITE_OK ||
        sqlite3_prepare_v2(w.db, "INSERT INTO topics VALUES(?, ?, ?, 'cdr', '')", -1,
                           &w.insert_topic, nullptr) != SQLITE_OK ||
        sqlite3_prepare_v2(w.db, "INSERT INTO messages(topic_id, timestamp, data) VALUES(?, ?, ?)",
                           -1, &w.insert_message, nullptr) != SQLITE_OK) {
      const std::string why = sqlite3_errmsg(w.db);
      sqlite3_close(w.db);
      w.db = nullptr;
      throw InputError(fmt::format("{}: {}", w.file, why));
    }
#else
    throw InputError("rosbag2 writer: sqlite3 storage needs AquaEV built with libsqlite3");
#endif
  } else {
    throw InputError(
        fmt::format("rosbag2 writer: unknown storage '{}' (mcap, sqlite3)", w.opt.storage));
  }
}

Rosbag2Writer::~Rosbag2Writer() {
  try {
    close();
  } catch (const std::exception&) {
  }
}

const std::string& Rosbag2Writer::file() const { return impl_->file; }

void Rosbag2Writer::write_events(const std::string& topic, TimeNs t_ns, const EventArray& events,
                                 int width, int height) {
  cdr::serialize_event_array(impl_->scratch, t_ns, "camera", events, width, height);
  impl_->message(topic, "dvs_msgs/msg/EventArray", t_ns, impl_->scratch);
}

void Rosbag2Writer::write_event_packet(const std::string& topic, TimeNs t_ns,
                                       const rosmsg::EventPacket& p) {
  cdr::serialize_event_packet(impl_->scratch, p);
  impl_->message(topic, "event_camera_msgs/msg/EventPacket", t_ns, impl_->scratch);
}

void Rosbag2Writer::write_imu(const std::string& topic, const ImuSample& s) {
  cdr::serialize_imu(impl_->scratch, "imu", s);
  impl_->message(topic, "sensor_msgs/msg/Imu", s.t_ns, impl_->scratch);
}

void Rosbag2Writer::write_pose(const std::string& topic, const PoseStamped& p) {
  cdr::serialize_pose_stamped(impl_->scratch, "world", p);
  impl_->message(topic, "geometry_msgs/msg/PoseStamped", p.t_ns, impl_->scratch);
}

void Rosbag2Writer::write_raw(const std::string& topic, const std::string& type, TimeNs t_ns,
                              std::span<const std::uint8_t> data) {
  impl_->message(topic, type, t_ns, data);
}

void Rosbag2Writer::close() {
  Impl& w = *impl_;
  if (w.closed) return;
  w.closed = true;
  if (w.opt.storage == "mcap") {
    w.finish_mcap();
  } else {
#if AQUAEV_IO_SQLITE
    sqlite3_finalize(w.insert_topic);
    sqlite3_finalize(w.insert_message);
    const bool ok = sqlite3_exec(w.db, "COMMIT;", nullptr, nullptr, nullptr) == SQLITE_OK;
    sqlite3_close(w.db);
    w.db = nullptr;
    if (!ok) throw InputError(fmt::format("{}: cannot commit", w.file));
#endif
  }
  if (w.opt.metadata) w.write_metadata();
}

}  // namespace aquaev::io
