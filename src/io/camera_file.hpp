#pragma once
/// \file Internal: one event camera's file (Prophesee RAW, AEDAT 4.0) read in blocks, so that a
/// source can combine a left file, an optional right file and an optional IMU CSV into one
/// stereo stream (camera_file_source.cpp).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/io/prophesee.hpp"

namespace aquaev::io::detail {

/// What a camera file holds, known after opening.
struct CameraFileInfo {
  std::string format;         ///< "raw" | "aedat4"
  std::string encoding;       ///< "evt3", "evt21-legacy", ... / the AEDAT4 compression
  std::string events_name;    ///< the event stream (AEDAT4: "<id> <name>"; RAW: the file)
  std::string imu_name;       ///< "" = no IMU read from this file
  int width = 0, height = 0;  ///< 0 = unknown
  std::string size_source;    ///< where the size came from (for the summary)
  TimeNs t_begin_ns = 0, t_end_ns = 0;
  bool begin_known = false, end_known = false;
  std::string note;  ///< anything the summary should say (e.g. other event streams)
};

/// Counted problems and totals of one camera file.
struct CameraFileCounts {
  DecodeCounts events;                ///< CD events: on/off, out of bounds, triggers, ...
  std::uint64_t bad_times = 0;        ///< AEDAT4 elements whose time does not fit (dropped)
  std::uint64_t truncated_bytes = 0;  ///< a cut tail (a partial word or packet)
  std::uint64_t frames = 0;           ///< AEDAT4 frame packets (skipped)
  std::uint64_t blocks = 0;           ///< blocks / packets read
};

/// Which streams to read.
struct CameraFileOptions {
  bool drop_out_of_bounds = true;
  std::string events_stream;  ///< AEDAT4: a stream name or id; "" or `default_name` = the first
  std::string default_events_name;
  bool want_imu = false;
  std::string imu_stream;  ///< AEDAT4: "" = none, `default_imu_name` = the first IMU stream
  std::string default_imu_name;
};

class CameraFile {
 public:
  virtual ~CameraFile() = default;
  /// Decodes the next block: appends events (file order) and IMU samples; false at the end.
  virtual bool read(EventArray& events, std::vector<ImuSample>& imu) = 0;
  [[nodiscard]] const CameraFileInfo& info() const { return info_; }
  [[nodiscard]] const CameraFileCounts& counts() const { return counts_; }

 protected:
  CameraFileInfo info_;
  CameraFileCounts counts_;
};

std::unique_ptr<CameraFile> open_raw_file(const std::string& path, const CameraFileOptions& o);
std::unique_ptr<CameraFile> open_aedat4_file(const std::string& path, const CameraFileOptions& o);

}  // namespace aquaev::io::detail
