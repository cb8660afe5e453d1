#include "imu_csv.hpp"

#include <array>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"

namespace aquaev::io::detail {

namespace {
constexpr std::array<std::string_view, 7> kColumns = {"t_ns", "ax", "ay", "az", "gx", "gy", "gz"};
}

ImuCsvReader::ImuCsvReader(const std::string& path) : reader_(std::filesystem::path(path)) {
  std::string_view line;
  if (!reader_.next(line)) throw InputError(fmt::format("{}: empty IMU CSV file", path));
  Fields f(line, reader_);
  bool ok = true;
  for (std::string_view want : kColumns) {
    try {
      ok = ok && f.token() == want;
    } catch (const InputError&) {
      ok = false;
    }
  }
  if (!ok) {
    throw InputError(fmt::format(
        "{}: the IMU CSV header must be 't_ns,ax,ay,az,gx,gy,gz' (time [ns], acceleration "
        "[m/s^2], angular rate [rad/s]); found '{}'",
        reader_.where(), line));
  }
}

bool ImuCsvReader::next(ImuSample& s) {
  std::string_view line;
  if (!reader_.next(line)) return false;
  Fields f(line, reader_);
  const std::int64_t t = f.integer();
  if (t < 0) throw InputError(fmt::format("{}: negative time {}", reader_.where(), t));
  s.t_ns = t;
  for (int i = 0; i < 3; ++i) s.acc[i] = f.number();
  for (int i = 0; i < 3; ++i) s.gyro[i] = f.number();
  if (!s.acc.allFinite() || !s.gyro.allFinite())
    throw InputError(fmt::format("{}: a value is not finite", reader_.where()));
  return true;
}

}  // namespace aquaev::io::detail
