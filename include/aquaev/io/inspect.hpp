#pragma once
/// \file What an input holds: topics (or files), types, counts, rates, time span, sensor size and
/// decoded event counts. Backs `aquaev inspect`.

#include <cstdint>
#include <string>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/io/recovery.hpp"

namespace aquaev::io {

/// One topic of a bag (or one stream of another format).
struct TopicSummary {
  std::string name;
  std::string type;
  std::string md5;
  std::string encoding;  ///< EventPacket encoding(s), e.g. "evt3"
  std::uint64_t messages = 0;
  double rate_hz = 0.0;                  ///< (messages - 1) / span of message times
  TimeNs t_first_ns = 0, t_last_ns = 0;  ///< message (record) times
  bool decoded = false;                  ///< the reader understands this type
  bool is_events = false;
  int width = 0, height = 0;  ///< sensor size (event topics; 0 = unknown)
  std::uint64_t events = 0, on = 0, off = 0;
  std::uint64_t out_of_bounds = 0;  ///< events outside the sensor size (not in events)
  std::uint64_t triggers = 0;       ///< external-trigger words (EVT) / trigger elements (AEDAT4)
  std::uint64_t empty_messages = 0;
  std::uint64_t out_of_order = 0;                    ///< events older than the topic's latest event
  TimeNs t_event_first_ns = 0, t_event_last_ns = 0;  ///< event (or sample) times
};

/// What inspect_input found.
struct InputSummary {
  std::string path;
  std::string format;   ///< rosbag | rosbag2 | ecd | hdf5 | raw | aedat4
  std::string storage;  ///< rosbag2: mcap | sqlite3 (else empty)
  std::uint64_t file_bytes = 0;
  TimeNs t_begin_ns = 0, t_end_ns = 0;
  std::uint64_t messages = 0;
  std::vector<TopicSummary> topics;
  std::vector<std::string> notes;  ///< what else the reader noticed (a cut tail, no size, ...)
  /// What was missing, damaged or cut in a chunked recording (ROS1 bag, rosbag2) and what was read
  /// anyway (empty for an intact input).
  RecoveryReport recovery;
};

/// Reads the whole input once (streaming) and summarises it. format: auto | rosbag | rosbag2 |
/// ecd | hdf5 | raw | aedat4.
/// Throws InputError when the input cannot be read.
InputSummary inspect_input(const std::string& path, const std::string& format = "auto");

/// The format of `path` by content: "rosbag" (magic "#ROSBAG V2.0"), "hdf5" (HDF5 signature),
/// "aedat4" (magic "#!AER-DAT4.0"), "raw" (a Prophesee `% ` header with an `evt` or `format`
/// line), "ecd" (a folder with events.txt, or left/ and right/ holding one), "rosbag2" (a folder
/// with metadata.yaml or .mcap / .db3 files, a metadata.yaml, an MCAP or SQLite file); throws
/// InputError otherwise.
std::string detect_format(const std::string& path);

}  // namespace aquaev::io
