#pragma once
/// \file Internal: IMU samples from a CSV file, for inputs whose IMU is recorded apart from the
/// events (SourceOptions::imu_file). Layout (one header line, then one sample per line):
///
///   t_ns,ax,ay,az,gx,gy,gz
///   1633953690976628000,-0.5926,-9.7206,-0.9553,0.1126,0.0450,-0.0029
///
/// t_ns: integer nanoseconds in the clock of the left event file; ax..az: specific force
/// [m/s^2]; gx..gz: angular rate [rad/s], all in the IMU frame. The header must name exactly
/// these columns (so a file in other units or another order is refused, not misread); '#' lines
/// and blank lines are skipped. A malformed line is an InputError naming file:line.

#include <string>

#include "aquaev/core/types.hpp"

#include "text_reader.hpp"

namespace aquaev::io::detail {

class ImuCsvReader {
 public:
  /// Opens the file and checks its header line; throws InputError.
  explicit ImuCsvReader(const std::string& path);
  /// The next sample; false at the end of the file.
  bool next(ImuSample& s);
  [[nodiscard]] const std::string& path() const { return reader_.path(); }

 private:
  LineReader reader_;
};

}  // namespace aquaev::io::detail
