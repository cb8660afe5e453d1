#pragma once
/// Test helper: writes AEDAT 4.0 files (the layout of aquaev/io/aedat4.hpp) with FlatBuffers
/// laid out by hand, front to back (vtables before their tables, offsets forward), aligned as
/// FlatBuffers requires. Packets of events, IMU samples (g, deg/s as DV stores them) and
/// triggers; compression none / LZ4 frame / Zstandard; optionally no data table (an unclosed
/// recording). Used by the AEDAT4 tests, the fuzz seed corpus and bench_io.

#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <lz4frame.h>
#include <zstd.h>

#include "aquaev/core/types.hpp"

namespace aquaev::io::test {

/// Appends little-endian values; offsets are patched once known.
class FbBytes {
 public:
  std::vector<std::uint8_t> b;
  [[nodiscard]] std::size_t pos() const { return b.size(); }
  void align(std::size_t n) {
    while (b.size() % n != 0) b.push_back(0);
  }
  /// Pads so that pos() + k is a multiple of n.
  void align_after(std::size_t k, std::size_t n) {
    while ((b.size() + k) % n != 0) b.push_back(0);
  }
  template <class T>
  std::size_t put(T v) {
    const std::size_t at = b.size();
    b.resize(at + sizeof(T));
    std::memcpy(b.data() + at, &v, sizeof(T));
    return at;
  }
  template <class T>
  void patch(std::size_t at, T v) {
    std::memcpy(b.data() + at, &v, sizeof(T));
  }
  /// A forward uoffset at `at` pointing to `target`.
  void link(std::size_t at, std::size_t target) {
    patch<std::uint32_t>(at, static_cast<std::uint32_t>(target - at));
  }
  /// A vtable for a table of `len` bytes with fields at `offsets` (0 = absent); returns its
  /// position. The table must follow (aligned to 8) and start with soffset = table - vtable.
  std::size_t vtable(std::uint16_t len, const std::vector<std::uint16_t>& offsets) {
    align(2);
    const std::size_t at = pos();
    put<std::uint16_t>(static_cast<std::uint16_t>(4 + 2 * offsets.size()));
    put<std::uint16_t>(len);
    for (std::uint16_t o : offsets) put<std::uint16_t>(o);
    return at;
  }
  /// Starts a table (aligned to 8) whose vtable is at `vt`; returns the table position.
  std::size_t table(std::size_t vt) {
    align(8);
    const std::size_t at = pos();
    put<std::int32_t>(static_cast<std::int32_t>(at - vt));
    return at;
  }
};

/// A FlatBuffer: root offset, 4-byte identifier, then the root table made by `body`
/// (which receives the bytes and the position the root offset must point to is returned).
template <class Body>
std::vector<std::uint8_t> flatbuffer(const char* ident, Body&& body, bool size_prefix = true) {
  FbBytes f;
  const std::size_t root = f.put<std::uint32_t>(0);
  f.b.insert(f.b.end(), ident, ident + 4);
  const std::size_t table = body(f);
  f.link(root, table);
  if (!size_prefix) return f.b;
  std::vector<std::uint8_t> out(4);
  const auto n = static_cast<std::uint32_t>(f.b.size());
  std::memcpy(out.data(), &n, 4);
  out.insert(out.end(), f.b.begin(), f.b.end());
  return out;
}

/// EventPacket { elements: [Event (int64 t_us, int16 x, int16 y, bool p), 16 bytes] }.
inline std::vector<std::uint8_t> event_packet(const EventArray& ev) {
  return flatbuffer("EVTS", [&](FbBytes& f) {
    const std::size_t vt = f.vtable(8, {4});
    const std::size_t t = f.table(vt);
    const std::size_t slot = f.put<std::uint32_t>(0);
    f.align_after(4, 8);
    f.link(slot, f.pos());
    f.put<std::uint32_t>(static_cast<std::uint32_t>(ev.size()));
    for (const Event& e : ev) {
      f.put<std::int64_t>(e.t_ns / 1000);
      f.put<std::int16_t>(static_cast<std::int16_t>(e.x));
      f.put<std::int16_t>(static_cast<std::int16_t>(e.y));
      f.put<std::uint8_t>(e.polarity ? 1 : 0);
      f.put<std::uint8_t>(0);
      f.put<std::uint16_t>(0);
    }
    return t;
  });
}

/// Writes a vector of tables at a slot: count, offsets, then each table made by `one(f, k)`.
template <class One>
void table_vector(FbBytes& f, std::size_t slot, std::size_t n, One&& one) {
  f.align(4);
  f.link(slot, f.pos());
  f.put<std::uint32_t>(static_cast<std::uint32_t>(n));
  std::vector<std::size_t> slots;
  for (std::size_t k = 0; k < n; ++k) slots.push_back(f.put<std::uint32_t>(0));
  for (std::size_t k = 0; k < n; ++k) f.link(slots[k], one(f, k));
}

/// One IMU sample as DV stores it: acceleration [g], angular rate [deg/s].
struct DvImu {
  std::int64_t t_us = 0;
  float temperature = 25.0f;
  float acc_g[3] = {0, 0, 0};
  float gyro_dps[3] = {0, 0, 0};
};

/// IMUPacket { elements: [IMU] }.
inline std::vector<std::uint8_t> imu_packet(const std::vector<DvImu>& s) {
  return flatbuffer("IMUS", [&](FbBytes& f) {
    const std::size_t vt = f.vtable(8, {4});
    const std::size_t t = f.table(vt);
    const std::size_t slot = f.put<std::uint32_t>(0);
    table_vector(f, slot, s.size(), [&](FbBytes& g, std::size_t k) {
      const std::size_t v = g.vtable(44, {8, 16, 20, 24, 28, 32, 36, 40});
      const std::size_t at = g.table(v);
      g.put<std::uint32_t>(0);  // pad: the int64 at +8
      g.put<std::int64_t>(s[k].t_us);
      g.put<float>(s[k].temperature);
      for (float a : s[k].acc_g) g.put<float>(a);
      for (float w : s[k].gyro_dps) g.put<float>(w);
      return at;
    });
    return t;
  });
}

/// TriggerPacket { elements: [Trigger {int64 t_us, int8 type}] }.
inline std::vector<std::uint8_t> trigger_packet(const std::vector<std::int64_t>& t_us,
                                                std::int8_t type = 6) {
  return flatbuffer("TRIG", [&](FbBytes& f) {
    const std::size_t vt = f.vtable(8, {4});
    const std::size_t t = f.table(vt);
    const std::size_t slot = f.put<std::uint32_t>(0);
    table_vector(f, slot, t_us.size(), [&](FbBytes& g, std::size_t k) {
      const std::size_t v = g.vtable(24, {8, 16});
      const std::size_t at = g.table(v);
      g.put<std::uint32_t>(0);
      g.put<std::int64_t>(t_us[k]);
      g.put<std::int8_t>(type);
      g.put<std::uint8_t>(0);
      g.put<std::uint16_t>(0);
      g.put<std::uint32_t>(0);
      return at;
    });
    return t;
  });
}

enum class Compress { kNone = 0, kLz4 = 1, kZstd = 3 };

inline std::vector<std::uint8_t> compress(const std::vector<std::uint8_t>& in, Compress c) {
  if (c == Compress::kNone) return in;
  std::vector<std::uint8_t> out;
  if (c == Compress::kLz4) {
    out.resize(LZ4F_compressFrameBound(in.size(), nullptr));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), nullptr);
    if (LZ4F_isError(n)) throw std::runtime_error("LZ4F_compressFrame failed");
    out.resize(n);
  } else {
    out.resize(ZSTD_compressBound(in.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3);
    if (ZSTD_isError(n)) throw std::runtime_error("ZSTD_compress failed");
    out.resize(n);
  }
  return out;
}

inline constexpr char kAedat4Magic[] = "#!AER-DAT4.0\r\n";

/// One stream of the file.
struct DvStream {
  int id = 0;
  std::string type;  // EVTS, IMUS, TRIG, FRME
  std::string name;
  int width = 0, height = 0;
};

/// Builds an AEDAT4 file in memory: header, packets, data table.
class Aedat4Builder {
 public:
  Aedat4Builder(std::vector<DvStream> streams, Compress c) : streams_(std::move(streams)), c_(c) {}

  void events(int stream, const EventArray& ev) { add(stream, event_packet(ev), ev.size(), ev); }
  void imu(int stream, const std::vector<DvImu>& s) {
    add(stream, imu_packet(s), s.size(), s.empty() ? 0 : s.front().t_us,
        s.empty() ? 0 : s.back().t_us);
  }
  void triggers(int stream, const std::vector<std::int64_t>& t_us) {
    add(stream, trigger_packet(t_us), t_us.size(), t_us.empty() ? 0 : t_us.front(),
        t_us.empty() ? 0 : t_us.back());
  }
  /// A packet with arbitrary (already compressed) body bytes.
  void raw_packet(int stream, const std::vector<std::uint8_t>& body) {
    packets_.push_back({stream, body, 0, 0, 0});
  }

  /// The file; with_table = false leaves dataTablePosition at -1 (an unclosed recording).
  [[nodiscard]] std::vector<std::uint8_t> bytes(bool with_table = true) const {
    std::vector<std::uint8_t> packets;
    std::vector<std::int64_t> offsets;
    const std::vector<std::uint8_t> hdr0 = header(0);
    const std::size_t base = 14 + 4 + hdr0.size();
    for (const Packet& p : packets_) {
      offsets.push_back(static_cast<std::int64_t>(base + packets.size()));
      const auto id = static_cast<std::int32_t>(p.stream);
      const auto n = static_cast<std::int32_t>(p.body.size());
      packets.insert(packets.end(), reinterpret_cast<const std::uint8_t*>(&id),
                     reinterpret_cast<const std::uint8_t*>(&id) + 4);
      packets.insert(packets.end(), reinterpret_cast<const std::uint8_t*>(&n),
                     reinterpret_cast<const std::uint8_t*>(&n) + 4);
      packets.insert(packets.end(), p.body.begin(), p.body.end());
    }
    const std::int64_t table_pos =
        with_table ? static_cast<std::int64_t>(base + packets.size()) : -1;
    const std::vector<std::uint8_t> hdr = header(table_pos);  // same size as hdr0
    std::vector<std::uint8_t> out(kAedat4Magic, kAedat4Magic + 14);
    const auto hn = static_cast<std::int32_t>(hdr.size());
    out.insert(out.end(), reinterpret_cast<const std::uint8_t*>(&hn),
               reinterpret_cast<const std::uint8_t*>(&hn) + 4);
    out.insert(out.end(), hdr.begin(), hdr.end());
    out.insert(out.end(), packets.begin(), packets.end());
    if (with_table) {
      const auto t = compress(table(offsets), c_);
      out.insert(out.end(), t.begin(), t.end());
    }
    return out;
  }
  void write(const std::string& path, bool with_table = true) const {
    const auto b = bytes(with_table);
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  }

  /// IOHeader { compression:int32, dataTablePosition:int64, infoNode:string } (not size
  /// prefixed: the file's int32 before it is its size).
  [[nodiscard]] std::vector<std::uint8_t> header(std::int64_t table_pos) const {
    const std::string x = xml();
    return flatbuffer(
        "IOHE",
        [&](FbBytes& f) {
          const std::size_t vt = f.vtable(24, {4, 16, 8});
          const std::size_t t = f.table(vt);
          f.put<std::int32_t>(static_cast<std::int32_t>(c_));
          const std::size_t str_slot = f.put<std::uint32_t>(0);
          f.put<std::uint32_t>(0);  // pad: the int64 at +16
          f.put<std::int64_t>(table_pos);
          f.align(4);
          f.link(str_slot, f.pos());
          f.put<std::uint32_t>(static_cast<std::uint32_t>(x.size()));
          f.b.insert(f.b.end(), x.begin(), x.end());
          f.b.push_back(0);
          return t;
        },
        /*size_prefix=*/false);
  }
  [[nodiscard]] std::string xml() const {
    std::string x =
        "<dv version=\"2.0\">\n    <node name=\"outInfo\" path=\"/mainloop/Recorder/outInfo/\">\n";
    for (const DvStream& s : streams_) {
      const std::string p = "/mainloop/Recorder/outInfo/" + std::to_string(s.id) + "/";
      x += "        <node name=\"" + std::to_string(s.id) + "\" path=\"" + p + "\">\n";
      x += "            <attr key=\"originalOutputName\" type=\"string\">" + s.name + "</attr>\n";
      x += "            <attr key=\"typeIdentifier\" type=\"string\">" + s.type + "</attr>\n";
      x += "            <node name=\"info\" path=\"" + p + "info/\">\n";
      if (s.width > 0) {
        x += "                <attr key=\"sizeX\" type=\"int\">" + std::to_string(s.width) +
             "</attr>\n";
        x += "                <attr key=\"sizeY\" type=\"int\">" + std::to_string(s.height) +
             "</attr>\n";
      }
      x += "                <attr key=\"source\" type=\"string\">TEST_0001</attr>\n";
      x += "            </node>\n        </node>\n";
    }
    x += "    </node>\n</dv>\n";
    return x;
  }

 private:
  struct Packet {
    int stream;
    std::vector<std::uint8_t> body;
    std::int64_t elements, t0, t1;
  };
  void add(int stream, const std::vector<std::uint8_t>& fb, std::size_t n, const EventArray& ev) {
    add(stream, fb, n, ev.empty() ? 0 : ev.front().t_ns / 1000,
        ev.empty() ? 0 : ev.back().t_ns / 1000);
  }
  void add(int stream, const std::vector<std::uint8_t>& fb, std::size_t n, std::int64_t t0,
           std::int64_t t1) {
    packets_.push_back({stream, compress(fb, c_), static_cast<std::int64_t>(n), t0, t1});
  }
  /// FileDataTable { Table: [FileDataDefinition {ByteOffset, PacketInfo, NumElements,
  /// TimestampStart, TimestampEnd}] }, size prefixed.
  [[nodiscard]] std::vector<std::uint8_t> table(const std::vector<std::int64_t>& offsets) const {
    return flatbuffer("FTAB", [&](FbBytes& f) {
      const std::size_t vt = f.vtable(8, {4});
      const std::size_t t = f.table(vt);
      const std::size_t slot = f.put<std::uint32_t>(0);
      table_vector(f, slot, packets_.size(), [&](FbBytes& g, std::size_t k) {
        const std::size_t v = g.vtable(48, {8, 16, 24, 32, 40});
        const std::size_t at = g.table(v);
        g.put<std::uint32_t>(0);
        g.put<std::int64_t>(offsets[k]);
        g.put<std::int32_t>(packets_[k].stream);
        g.put<std::int32_t>(static_cast<std::int32_t>(packets_[k].body.size()));
        g.put<std::int64_t>(packets_[k].elements);
        g.put<std::int64_t>(packets_[k].t0);
        g.put<std::int64_t>(packets_[k].t1);
        return at;
      });
      return t;
    });
  }

  std::vector<DvStream> streams_;
  Compress c_;
  std::vector<Packet> packets_;
};

/// Writes an AEDAT4 file packet by packet, holding one packet at a time; no data table (as a
/// recording that was not closed). For long files (bench_io).
class Aedat4StreamWriter {
 public:
  Aedat4StreamWriter(const std::string& path, std::vector<DvStream> streams, Compress c)
      : out_(path, std::ios::binary), c_(c) {
    const auto h = Aedat4Builder(std::move(streams), c).header(-1);
    const auto n = static_cast<std::int32_t>(h.size());
    out_.write(kAedat4Magic, 14);
    out_.write(reinterpret_cast<const char*>(&n), 4);
    out_.write(reinterpret_cast<const char*>(h.data()), static_cast<std::streamsize>(h.size()));
  }
  void events(int stream, const EventArray& ev) { packet(stream, event_packet(ev)); }
  void imu(int stream, const std::vector<DvImu>& s) { packet(stream, imu_packet(s)); }

 private:
  void packet(int stream, const std::vector<std::uint8_t>& fb) {
    const auto body = compress(fb, c_);
    const std::int32_t head[2] = {stream, static_cast<std::int32_t>(body.size())};
    out_.write(reinterpret_cast<const char*>(head), 8);
    out_.write(reinterpret_cast<const char*>(body.data()),
               static_cast<std::streamsize>(body.size()));
  }
  std::ofstream out_;
  Compress c_;
};

}  // namespace aquaev::io::test
