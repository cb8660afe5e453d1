#pragma once
/// \file AEDAT 4.0 files (iniVation DV, dv-processing), read by hand: no DV SDK, no flatc
/// generated code. Layout (little endian):
///
///   "#!AER-DAT4.0\r\n", int32 n, IOHeader FlatBuffer (n bytes: compression, dataTablePosition,
///   infoNode = XML naming the streams), then packets: int32 stream id, int32 size, `size` bytes
///   compressed (none / LZ4 frame / Zstandard) holding a size-prefixed FlatBuffer:
///   EVTS EventPacket {[Event {int64 t_us, int16 x, int16 y, bool polarity}]},
///   IMUS IMUPacket {[IMU {int64 t_us, float temperature, accelerometer xyz [g], gyroscope xyz
///   [deg/s], magnetometer xyz}]}, TRIG TriggerPacket {[Trigger {int64 t_us, int8 type}]},
///   FRME Frame (skipped, counted); the FileDataTable at dataTablePosition (time span per packet).
///
/// Every offset and length of a FlatBuffer is checked against its buffer; a packet is at most
/// kMaxPacketBytes compressed and decompressed. Errors are InputError naming the file, the
/// packet's byte offset and its stream. A packet cut by the end of the file (a recording that
/// was not closed, so it has no data table) ends the stream and is counted (truncated_bytes);
/// memory is one packet at a time.

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "aquaev/core/types.hpp"

namespace aquaev::io::aedat4 {

/// Largest packet accepted, compressed or decompressed (a format sanity bound).
constexpr std::size_t kMaxPacketBytes = std::size_t{256} << 20;
/// Standard gravity: DV stores acceleration in g.
constexpr double kStandardGravity = 9.80665;

enum class Compression { kNone = 0, kLz4 = 1, kLz4High = 2, kZstd = 3, kZstdHigh = 4 };
const char* to_string(Compression c);

/// One stream of the file, from the IOHeader's infoNode.
struct StreamInfo {
  std::int32_t id = 0;
  std::string type;           ///< typeIdentifier: EVTS, IMUS, TRIG, FRME, ...
  std::string name;           ///< originalOutputName, e.g. "events"
  std::string source;         ///< info/source, e.g. "DAVIS346_00000104"
  int width = 0, height = 0;  ///< info/sizeX, sizeY (0 = not stated)
};

/// Parses the infoNode XML into streams (nodes `.../outInfo/<id>/` with their attributes).
/// Throws InputError when a stream node has no integer id or no typeIdentifier.
std::vector<StreamInfo> parse_info_node(std::string_view xml);

/// What one packet held, decoded.
struct Packet {
  std::int32_t stream_id = -1;
  const StreamInfo* stream = nullptr;
  std::uint64_t offset = 0;              ///< byte offset of the packet header in the file
  EventArray events;                     ///< EVTS: in file order, t = t_us * 1000
  std::vector<ImuSample> imu;            ///< IMUS: SI units (m/s^2, rad/s)
  std::uint64_t triggers = 0;            ///< TRIG: elements
  std::uint64_t frames = 0;              ///< FRME: 1 per packet (not decoded)
  std::uint64_t negative_coords = 0;     ///< EVTS elements with x or y < 0 (dropped)
  std::uint64_t bad_times = 0;           ///< elements whose time does not fit int64 ns (dropped)
  TimeNs t_first_ns = 0, t_last_ns = 0;  ///< first / last element time (when any)
  bool has_time = false;
};

/// Decodes one decompressed packet body (a size-prefixed FlatBuffer) of stream type `type` into
/// p (its vectors are cleared first). Unknown types decode to nothing. Throws InputError for a
/// malformed buffer (an offset or length outside it, a file identifier of another type).
void decode_packet(std::string_view type, std::span<const std::uint8_t> body, Packet& p);

/// Reads an AEDAT 4.0 file packet by packet.
class Reader {
 public:
  /// Opens the file and parses the header and the data table (if present and readable).
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  [[nodiscard]] const std::vector<StreamInfo>& streams() const { return streams_; }
  [[nodiscard]] Compression compression() const { return compression_; }
  [[nodiscard]] std::uint64_t file_bytes() const { return file_bytes_; }
  /// Where the packets end: the data table's position, or the end of the file without one.
  [[nodiscard]] std::uint64_t packets_end() const { return end_; }
  /// True when the file has a readable data table (a closed recording).
  [[nodiscard]] bool has_table() const { return table_ok_; }
  /// From the data table: the time span of the packets of stream `id` (nullopt without table or
  /// packets).
  [[nodiscard]] std::optional<std::pair<TimeNs, TimeNs>> table_span(std::int32_t id) const;
  /// From the data table: packets and elements of stream `id`.
  [[nodiscard]] std::pair<std::uint64_t, std::uint64_t> table_counts(std::int32_t id) const;

  /// Only these streams are decompressed and decoded; the others are skipped (default: all).
  void select(const std::vector<std::int32_t>& ids);
  /// The next packet of a selected stream; false at the end. Throws InputError.
  bool next(Packet& p);
  /// Bytes of a packet cut by the end of the file (0 for a complete file).
  [[nodiscard]] std::uint64_t truncated_bytes() const { return truncated_bytes_; }
  /// Packets skipped because their stream is not selected.
  [[nodiscard]] std::uint64_t skipped_packets() const { return skipped_packets_; }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  struct TableEntry {
    std::int32_t stream;
    std::int64_t elements, t_start, t_end;
  };
  void read_table(std::int64_t position);
  /// Decompresses src into out_ (kNone: copies); throws InputError.
  std::span<const std::uint8_t> decompress(std::span<const std::uint8_t> src, std::uint64_t at);
  const StreamInfo* find(std::int32_t id) const;

  std::string path_;
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::unique_ptr<std::FILE, Closer> f_;
  std::uint64_t file_bytes_ = 0, pos_ = 0, end_ = 0;
  Compression compression_ = Compression::kNone;
  std::vector<StreamInfo> streams_;
  std::vector<bool> selected_;  // by index into streams_
  std::vector<std::uint8_t> raw_, out_;
  std::vector<TableEntry> table_;
  bool table_ok_ = false;
  std::uint64_t truncated_bytes_ = 0, skipped_packets_ = 0;
  struct Codec;
  std::unique_ptr<Codec> codec_;
};

}  // namespace aquaev::io::aedat4
