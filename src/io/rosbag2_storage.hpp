#pragma once
/// \file Internal: one rosbag2 storage file (MCAP or SQLite) behind one interface.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/io/recovery.hpp"

namespace aquaev::io::detail {

class Rosbag2Storage {
 public:
  struct Topic {
    std::uint32_t id = 0;  ///< the file's own topic / channel id
    std::string name, type, serialization;
    std::uint64_t messages = 0;  ///< 0 when the file does not say
  };
  virtual ~Rosbag2Storage() = default;
  [[nodiscard]] virtual const std::vector<Topic>& topics() const = 0;
  [[nodiscard]] virtual TimeNs begin_ns() const = 0;
  [[nodiscard]] virtual TimeNs end_ns() const = 0;
  /// Only these topic ids are returned by next(). Call before the first next().
  virtual void select(const std::vector<std::uint32_t>& ids) = 0;
  /// The next message in time order; false at the end (or, counted in recovery(), where the
  /// file is damaged beyond reading).
  virtual bool next(std::uint32_t& id, TimeNs& t, std::span<const std::uint8_t>& data) = 0;
  [[nodiscard]] virtual const RecoveryReport& recovery() const = 0;
  /// A second reader of the same file at its start (nothing selected, no second scan).
  [[nodiscard]] virtual std::unique_ptr<Rosbag2Storage> clone() const = 0;
};

std::unique_ptr<Rosbag2Storage> open_mcap_storage(const std::string& path);
/// Throws InputError when built without libsqlite3.
std::unique_ptr<Rosbag2Storage> open_sqlite_storage(const std::string& path);

}  // namespace aquaev::io::detail
