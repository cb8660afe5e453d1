/// rosbag2's sqlite3 storage: tables `topics(id, name, type, serialization_format, ...)` and
/// `messages(id, topic_id, timestamp, data)` with the index `timestamp_idx`; read with Debian's
/// libsqlite3, read-only, one statement streaming the rows in timestamp order (SQLite walks the
/// index; memory is its page cache, not the file's length).

#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/rosbag2_reader.hpp"

#include "rosbag2_storage.hpp"

#if AQUAEV_IO_SQLITE
#include <sqlite3.h>
#endif

namespace aquaev::io {

#if AQUAEV_IO_SQLITE

namespace detail {
namespace {

class SqliteStorage final : public Rosbag2Storage {
 public:
  explicit SqliteStorage(const std::string& path) : path_(path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr) !=
        SQLITE_OK) {
      const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw InputError(fmt::format("{}: cannot open as SQLite ({})", path, why));
    }
    try {
      sqlite3_stmt* st = prepare(
          "SELECT id, name, type, serialization_format FROM topics ORDER BY id", "list topics");
      int rc = 0;
      while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        Topic t;
        t.id = static_cast<std::uint32_t>(sqlite3_column_int64(st, 0));
        t.name = text(st, 1);
        t.type = text(st, 2);
        t.serialization = text(st, 3);
        topics_.push_back(std::move(t));
      }
      sqlite3_finalize(st);
      if (rc != SQLITE_DONE) fail("list topics");
      st = prepare("SELECT MIN(timestamp), MAX(timestamp) FROM messages", "read the time span");
      if (sqlite3_step(st) == SQLITE_ROW) {
        begin_ = sqlite3_column_int64(st, 0);
        end_ = sqlite3_column_int64(st, 1);
      }
      sqlite3_finalize(st);
    } catch (...) {
      sqlite3_close(db_);
      throw;
    }
  }
  ~SqliteStorage() override {
    sqlite3_finalize(rows_);
    sqlite3_close(db_);
  }
  SqliteStorage(const SqliteStorage&) = delete;
  SqliteStorage& operator=(const SqliteStorage&) = delete;

  [[nodiscard]] const std::vector<Topic>& topics() const override { return topics_; }
  [[nodiscard]] TimeNs begin_ns() const override { return begin_; }
  [[nodiscard]] TimeNs end_ns() const override { return end_; }
  [[nodiscard]] const RecoveryReport& recovery() const override { return recovery_; }
  [[nodiscard]] std::unique_ptr<Rosbag2Storage> clone() const override {
    return std::make_unique<SqliteStorage>(path_);
  }

  void select(const std::vector<std::uint32_t>& ids) override {
    ids_ = ids;
    selected_ = true;
  }

  bool next(std::uint32_t& id, TimeNs& t, std::span<const std::uint8_t>& data) override {
    if (done_) return false;
    if (rows_ == nullptr) start();
    const int rc = sqlite3_step(rows_);
    if (rc == SQLITE_ROW) {
      id = static_cast<std::uint32_t>(sqlite3_column_int64(rows_, 0));
      t = sqlite3_column_int64(rows_, 1);
      const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(rows_, 2));
      data = {p, static_cast<std::size_t>(sqlite3_column_bytes(rows_, 2))};
      ++rows_read_;
      return true;
    }
    done_ = true;
    if (rc != SQLITE_DONE) {
      // A damaged file: what came before is kept, the rest cannot be reached in order.
      ++recovery_.damaged_chunks;
      recovery_.truncated = recovery_.truncated || rc == SQLITE_CORRUPT;
      recovery_.note(fmt::format(
          "{}: the database is damaged after {} messages (SQLite: {}); the rest is not read", path_,
          rows_read_, sqlite3_errmsg(db_)));
    }
    return false;
  }

 private:
  void start() {
    std::string sql = "SELECT topic_id, timestamp, data FROM messages";
    if (selected_) {
      sql += " WHERE topic_id IN (";
      for (std::size_t i = 0; i < ids_.size(); ++i)
        sql += fmt::format("{}{}", i ? "," : "", ids_[i]);
      sql += ")";
    }
    sql += " ORDER BY timestamp";  // timestamp_idx: index order, ties by row id
    rows_ = prepare(sql.c_str(), "read the messages");
  }
  sqlite3_stmt* prepare(const char* sql, const char* what) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db_, sql, -1, &st, nullptr) != SQLITE_OK) fail(what);
    return st;
  }
  [[noreturn]] void fail(const char* what) const {
    throw InputError(fmt::format("{}: not a readable rosbag2 SQLite file (cannot {}: {}){}", path_,
                                 what, sqlite3_errmsg(db_), cut_note()));
  }
  /// "; the file is cut off ..." when it is shorter than its header says (SQLite refuses such a
  /// file as a whole), else "".
  [[nodiscard]] std::string cut_note() const {
    std::ifstream in(path_, std::ios::binary);
    unsigned char h[32] = {};
    in.read(reinterpret_cast<char*>(h), sizeof h);
    if (in.gcount() != sizeof h) return {};
    std::uint64_t page = (std::uint64_t{h[16]} << 8) | h[17];
    if (page == 1) page = 65536;
    const std::uint64_t pages = (std::uint64_t{h[28]} << 24) | (std::uint64_t{h[29]} << 16) |
                                (std::uint64_t{h[30]} << 8) | h[31];
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(path_, ec);
    if (ec || page == 0 || size >= page * pages) return {};
    return fmt::format(
        "; the file is cut off: {} bytes of the {} its header states (a recording interrupted?); "
        "SQLite cannot read a cut database",
        size, page * pages);
  }
  static std::string text(sqlite3_stmt* st, int col) {
    const unsigned char* p = sqlite3_column_text(st, col);
    return p == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(p));
  }

  std::string path_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* rows_ = nullptr;
  std::vector<Topic> topics_;
  std::vector<std::uint32_t> ids_;
  bool selected_ = false, done_ = false;
  std::uint64_t rows_read_ = 0;
  TimeNs begin_ = 0, end_ = 0;
  RecoveryReport recovery_;
};

}  // namespace

std::unique_ptr<Rosbag2Storage> open_sqlite_storage(const std::string& path) {
  return std::make_unique<SqliteStorage>(path);
}

}  // namespace detail

bool rosbag2_sqlite_available() { return true; }

#else

namespace detail {
std::unique_ptr<Rosbag2Storage> open_sqlite_storage(const std::string& path) {
  throw InputError(fmt::format(
      "{}: rosbag2 SQLite storage needs AquaEV built with libsqlite3 (Debian libsqlite3-dev; "
      "scripts/install-deps.sh)",
      path));
}
}  // namespace detail

bool rosbag2_sqlite_available() { return false; }

#endif

}  // namespace aquaev::io
