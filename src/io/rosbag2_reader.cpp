/// rosbag2 folders: metadata.yaml (rosbag2_bagfile_information: storage_identifier,
/// relative_file_paths, topics_with_message_count, compression_format / compression_mode,
/// starting_time, duration) and the storage files it lists, read one after the other.

#include "aquaev/io/rosbag2_reader.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/mcap_reader.hpp"

#include "bytes.hpp"
#include "decompress.hpp"
#include "rosbag2_storage.hpp"

namespace aquaev::io {

namespace fs = std::filesystem;

namespace detail {
namespace {

/// An MCAP file as rosbag2 storage: a topic per channel (type = the schema name).
class McapStorage final : public Rosbag2Storage {
 public:
  explicit McapStorage(const std::string& path) : McapStorage(std::make_unique<McapReader>(path)) {}
  explicit McapStorage(std::unique_ptr<McapReader> r) : reader_(std::move(r)) {
    for (const auto& [id, c] : reader_->channels()) {
      Topic t;
      t.id = id;
      t.name = c.topic;
      t.type = c.schema_name;
      t.serialization = c.message_encoding;
      t.messages = reader_->counts_known() ? c.messages : 0;
      topics_.push_back(std::move(t));
    }
  }
  [[nodiscard]] const std::vector<Topic>& topics() const override { return topics_; }
  [[nodiscard]] TimeNs begin_ns() const override { return reader_->begin_ns(); }
  [[nodiscard]] TimeNs end_ns() const override { return reader_->end_ns(); }
  [[nodiscard]] const RecoveryReport& recovery() const override { return reader_->recovery(); }
  [[nodiscard]] std::unique_ptr<Rosbag2Storage> clone() const override {
    return std::make_unique<McapStorage>(reader_->clone());
  }
  void select(const std::vector<std::uint32_t>& ids) override {
    std::vector<std::uint16_t> ch;
    for (std::uint32_t i : ids) ch.push_back(static_cast<std::uint16_t>(i));
    reader_->select(ch);
  }
  bool next(std::uint32_t& id, TimeNs& t, std::span<const std::uint8_t>& data) override {
    McapMessage m;
    if (!reader_->next(m)) return false;
    id = m.channel;
    t = m.log_time_ns;
    data = m.data;
    return true;
  }

 private:
  std::unique_ptr<McapReader> reader_;
  std::vector<Topic> topics_;
};

}  // namespace

std::unique_ptr<Rosbag2Storage> open_mcap_storage(const std::string& path) {
  return std::make_unique<McapStorage>(path);
}

}  // namespace detail

namespace {

bool has_magic(const fs::path& p, const char* magic, std::size_t n) {
  std::ifstream in(p, std::ios::binary);
  std::string head(n, '\0');
  in.read(head.data(), static_cast<std::streamsize>(n));
  return static_cast<std::size_t>(in.gcount()) == n && std::memcmp(head.data(), magic, n) == 0;
}

/// "mcap" or "sqlite3" by content (then by extension); "" when neither.
std::string storage_of(const fs::path& p) {
  if (has_magic(p, "\x89MCAP0\r\n", 8)) return "mcap";
  if (has_magic(p, "SQLite format 3", 16)) return "sqlite3";
  if (p.extension() == ".mcap") return "mcap";
  if (p.extension() == ".db3") return "sqlite3";
  return "";
}

/// The split index N of "name_N.ext" (rosbag2's file naming), for ordering; -1 without one.
long split_index(const fs::path& p) {
  const std::string stem = p.stem().string();
  const auto us = stem.rfind('_');
  if (us == std::string::npos || us + 1 == stem.size()) return -1;
  long n = 0;
  for (std::size_t i = us + 1; i < stem.size(); ++i) {
    if (stem[i] < '0' || stem[i] > '9') return -1;
    n = n * 10 + (stem[i] - '0');
    if (n > 1'000'000'000) return -1;
  }
  return n;
}

struct Metadata {
  std::string storage, compression_format, compression_mode;
  std::vector<std::string> files;
  std::map<std::string, std::uint64_t> counts;  // topic -> messages
  TimeNs start = 0, duration = 0;
  bool has_time = false;
};

Metadata read_metadata(const fs::path& file) {
  Metadata m;
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}: not readable YAML ({})", file.string(), e.what()));
  }
  const YAML::Node info = root["rosbag2_bagfile_information"];
  if (!info || !info.IsMap())
    throw InputError(fmt::format("{}: no rosbag2_bagfile_information: not a rosbag2 metadata file",
                                 file.string()));
  try {
    if (info["storage_identifier"]) m.storage = info["storage_identifier"].as<std::string>();
    if (info["compression_format"])
      m.compression_format = info["compression_format"].as<std::string>();
    if (info["compression_mode"]) m.compression_mode = info["compression_mode"].as<std::string>();
    if (const YAML::Node f = info["relative_file_paths"]; f && f.IsSequence()) {
      for (const auto& p : f) m.files.push_back(p.as<std::string>());
    }
    if (const YAML::Node t = info["topics_with_message_count"]; t && t.IsSequence()) {
      for (const auto& e : t) {
        const YAML::Node meta = e["topic_metadata"];
        if (meta && meta["name"] && e["message_count"])
          m.counts[meta["name"].as<std::string>()] = e["message_count"].as<std::uint64_t>();
      }
    }
    if (info["starting_time"] && info["starting_time"]["nanoseconds_since_epoch"] &&
        info["duration"] && info["duration"]["nanoseconds"]) {
      m.start = info["starting_time"]["nanoseconds_since_epoch"].as<TimeNs>();
      m.duration = info["duration"]["nanoseconds"].as<TimeNs>();
      m.has_time = true;
    }
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}: malformed rosbag2 metadata ({})", file.string(), e.what()));
  }
  return m;
}

}  // namespace

Rosbag2Reader::Rosbag2Reader(const std::string& path) : path_(path) {
  const fs::path p(path);
  std::error_code ec;
  fs::path folder;
  Metadata meta;
  bool have_meta = false;
  if (fs::is_directory(p, ec)) {
    folder = p;
    if (fs::is_regular_file(p / "metadata.yaml", ec)) {
      meta = read_metadata(p / "metadata.yaml");
      have_meta = true;
      for (const auto& f : meta.files) files_.push_back((p / f).string());
    } else {
      std::vector<fs::path> found;
      for (const auto& e : fs::directory_iterator(p, ec)) {
        const auto ext = e.path().extension();
        if (e.is_regular_file(ec) && (ext == ".mcap" || ext == ".db3" || ext == ".zstd"))
          found.push_back(e.path());
      }
      std::sort(found.begin(), found.end(), [](const fs::path& a, const fs::path& b) {
        const long ia = split_index(a), ib = split_index(b);
        return ia != ib ? ia < ib : a < b;
      });
      for (const auto& f : found) files_.push_back(f.string());
      if (files_.empty())
        throw InputError(fmt::format(
            "{}: a folder without metadata.yaml and without .mcap / .db3 files: not a rosbag2 "
            "folder",
            path));
      recovery_.note(fmt::format(
          "no metadata.yaml (the recording was not closed?): reading the {} storage file(s) found "
          "in the folder",
          files_.size()));
    }
  } else if (fs::is_regular_file(p, ec)) {
    folder = p.parent_path();
    if (p.filename() == "metadata.yaml") {
      meta = read_metadata(p);
      have_meta = true;
      for (const auto& f : meta.files) files_.push_back((folder / f).string());
    } else {
      files_.push_back(path);
      // The folder's metadata (if this file belongs to it) says how messages are compressed.
      if (fs::is_regular_file(folder / "metadata.yaml", ec)) {
        try {
          Metadata m = read_metadata(folder / "metadata.yaml");
          if (std::find(m.files.begin(), m.files.end(), p.filename().string()) != m.files.end()) {
            meta.compression_format = m.compression_format;
            meta.compression_mode = m.compression_mode;
          }
        } catch (const InputError&) {
        }
      }
    }
  } else {
    throw InputError(fmt::format("{}: no such file or folder", path));
  }
  if (have_meta && files_.empty())
    throw InputError(fmt::format("{}: metadata.yaml lists no storage files", path));

  std::string mode = meta.compression_mode;
  std::transform(mode.begin(), mode.end(), mode.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (mode == "FILE" || std::any_of(files_.begin(), files_.end(), [](const std::string& f) {
        return fs::path(f).extension() == ".zstd";
      })) {
    throw InputError(fmt::format(
        "{}: the bag's storage files are compressed whole ({}, compression_mode FILE); "
        "decompress them first (`zstd -d FILE.zstd` for each, then drop compression_* and the "
        ".zstd suffixes in metadata.yaml)",
        path, meta.compression_format.empty() ? "zstd" : meta.compression_format));
  }
  if (mode == "MESSAGE") {
    if (meta.compression_format != "zstd")
      throw InputError(fmt::format("{}: per-message compression '{}' is not supported (zstd is)",
                                   path, meta.compression_format));
    if (!detail::codec_available("zstd"))
      throw InputError(
          fmt::format("{}: the bag's messages are zstd-compressed, but AquaEV was built without "
                      "libzstd (Debian libzstd-dev; scripts/install-deps.sh)",
                      path));
    compression_ = "zstd";
  }

  // List the topics of every file (the first stays open for playback).
  std::map<std::string, std::size_t> index;
  bool any_time = false;
  std::vector<std::string> present;
  for (std::size_t i = 0; i < files_.size(); ++i) {
    if (!fs::is_regular_file(files_[i], ec)) {
      recovery_.note(fmt::format("{}: listed in metadata.yaml but missing; skipped", files_[i]));
      ++recovery_.damaged_chunks;
      continue;
    }
    present.push_back(files_[i]);
  }
  files_ = present;
  if (files_.empty())
    throw InputError(fmt::format("{}: none of the bag's storage files exist", path));
  for (std::size_t i = 0; i < files_.size(); ++i) {
    if (i > 0 || !current_) open_file(i);
    for (const auto& t : current_->topics()) {
      auto [it, added] = index.emplace(t.name, topics_.size());
      if (added) {
        Rosbag2Topic topic;
        topic.name = t.name;
        topic.type = t.type;
        topic.serialization_format = t.serialization;
        topics_.push_back(std::move(topic));
      }
      topics_[it->second].messages += t.messages;
    }
    if (current_->end_ns() != 0 || current_->begin_ns() != 0) {
      begin_ns_ = any_time ? std::min(begin_ns_, current_->begin_ns()) : current_->begin_ns();
      end_ns_ = any_time ? std::max(end_ns_, current_->end_ns()) : current_->end_ns();
      any_time = true;
    }
  }
  if (!any_time && meta.has_time) {
    begin_ns_ = meta.start;
    end_ns_ = meta.start + meta.duration;
  }
  for (auto& t : topics_) {
    auto it = meta.counts.find(t.name);
    if (it != meta.counts.end()) t.messages = it->second;
  }
  for (const auto& listed : meta.counts) {
    const std::string& name = listed.first;
    const std::uint64_t count = listed.second;
    if (std::none_of(topics_.begin(), topics_.end(),
                     [&](const Rosbag2Topic& t) { return t.name == name; })) {
      recovery_.lost_messages += count;
      recovery_.note(fmt::format(
          "metadata.yaml lists topic {} ({} messages), which the storage files do not hold", name,
          count));
    }
  }
  folder_notes_ = recovery_;
  delivered_.assign(topics_.size(), 0);
  // Playback starts at the first file (still open when there is only one).
  if (files_.size() > 1) {
    open_file(0);
  } else {
    map_topics();
  }
  storage_ = storage_of(files_.front());
}

Rosbag2Reader::~Rosbag2Reader() = default;

Rosbag2Reader::Rosbag2Reader(const Rosbag2Reader& o, CloneTag)
    : path_(o.path_),
      files_(o.files_),
      storage_(o.storage_),
      compression_(o.compression_),
      topics_(o.topics_),
      begin_ns_(o.begin_ns_),
      end_ns_(o.end_ns_),
      recovery_(o.folder_notes_),
      folder_notes_(o.folder_notes_),
      delivered_(o.topics_.size(), 0) {
  if (o.current_ && o.current_index_ == 0) {
    current_ = o.current_->clone();
    current_index_ = 0;
    map_topics();
  } else {
    open_file(0);
  }
}

std::unique_ptr<Rosbag2Reader> Rosbag2Reader::clone() const {
  return std::unique_ptr<Rosbag2Reader>(new Rosbag2Reader(*this, CloneTag{}));
}

void Rosbag2Reader::open_file(std::size_t i) {
  current_.reset();
  const std::string kind = storage_of(files_[i]);
  if (kind == "mcap") {
    current_ = detail::open_mcap_storage(files_[i]);
  } else if (kind == "sqlite3") {
    current_ = detail::open_sqlite_storage(files_[i]);
  } else {
    throw InputError(
        fmt::format("{}: neither MCAP nor SQLite: not a rosbag2 storage file", files_[i]));
  }
  current_index_ = i;
  map_topics();
}

void Rosbag2Reader::map_topics() {
  to_global_.clear();
  std::vector<std::uint32_t> ids;
  for (const auto& t : current_->topics()) {
    if (t.id >= to_global_.size()) {
      if (t.id > 0xFFFFFF)
        throw InputError(
            fmt::format("{}: topic id {} is implausible", files_[current_index_], t.id));
      to_global_.resize(t.id + 1, -1);
    }
    const auto it = std::find_if(topics_.begin(), topics_.end(),
                                 [&](const Rosbag2Topic& g) { return g.name == t.name; });
    if (it == topics_.end()) continue;  // the listing pass: not known yet
    const auto g = static_cast<std::uint32_t>(it - topics_.begin());
    to_global_[t.id] = g;
    if (selected_.empty() || (g < selected_.size() && selected_[g])) ids.push_back(t.id);
  }
  if (!selected_.empty()) current_->select(ids);
}

void Rosbag2Reader::select(const std::vector<std::uint32_t>& topics) {
  selected_.assign(std::max<std::size_t>(topics_.size(), 1), false);
  for (std::uint32_t t : topics) {
    if (t < topics_.size()) selected_[t] = true;
  }
  if (current_) map_topics();
}

bool Rosbag2Reader::next(Rosbag2Message& out) {
  while (current_) {
    std::uint32_t id = 0;
    TimeNs t = 0;
    std::span<const std::uint8_t> data;
    if (current_->next(id, t, data)) {
      if (id >= to_global_.size() || to_global_[id] < 0) continue;
      const auto g = static_cast<std::uint32_t>(to_global_[id]);
      if (!selected_.empty() && (g >= selected_.size() || !selected_[g])) continue;
      if (!compression_.empty()) {
        try {
          if (!inflated_) inflated_ = std::make_unique<detail::Bytes>();
          detail::inflate_zstd(data, *inflated_);
        } catch (const std::exception& e) {
          ++recovery_.damaged_chunks;
          ++recovery_.lost_messages;
          recovery_.note(
              fmt::format("{}: a message of {} at {} ns does not decompress ({}): skipped",
                          files_[current_index_], topics_[g].name, t, e.what()));
          continue;
        }
        data = std::span<const std::uint8_t>(inflated_->data(), inflated_->size());
      }
      ++delivered_[g];
      out.topic = g;
      out.t_ns = t;
      out.data = data;
      return true;
    }
    recovery_.merge(current_->recovery());
    if (current_index_ + 1 < files_.size()) {
      open_file(current_index_ + 1);
    } else {
      current_.reset();
      check_counts();
    }
  }
  return false;
}

void Rosbag2Reader::check_counts() {
  // Damage a storage cannot see (SQLite pages have no checksums) shows as fewer messages than
  // metadata.yaml (or the MCAP statistics) list.
  std::uint64_t missing = 0;
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    const bool wanted = selected_.empty() || (i < selected_.size() && selected_[i]);
    if (!wanted || topics_[i].messages == 0 || delivered_[i] >= topics_[i].messages) continue;
    missing += topics_[i].messages - delivered_[i];
    recovery_.note(fmt::format("{}: {} of the {} messages the bag lists were read", topics_[i].name,
                               delivered_[i], topics_[i].messages));
  }
  // Chunk losses counted on the way are part of this shortfall, not in addition to it.
  recovery_.lost_messages = std::max(recovery_.lost_messages, missing);
}

RecoveryReport Rosbag2Reader::recovery() const {
  RecoveryReport r = recovery_;
  if (current_) r.merge(current_->recovery());
  return r;
}

}  // namespace aquaev::io
