#pragma once
/// Helpers shared by the io tests: temporary folders, the real-data path.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace aquaev::io::test {

/// A fresh folder under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("aquaev_io_" + std::to_string(rd()) + "_" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// The bytes of a file.
inline std::vector<char> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
/// Writes the first n bytes of b to path.
inline void spill(const std::string& path, const std::vector<char>& b, std::size_t n) {
  std::ofstream(path, std::ios::binary).write(b.data(), static_cast<std::streamsize>(n));
}

/// ../shared/data/<rel> from the repository root (tests run there).
inline std::string shared_data(const std::string& rel) {
  return (std::filesystem::path(AQUAEV_SOURCE_DIR) / ".." / "shared" / "data" / rel).string();
}

inline std::uint32_t le32(const std::vector<char>& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}
inline std::uint64_t le64(const std::vector<char>& b, std::size_t at) {
  std::uint64_t v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}

/// Where a file's records, messages and length fields are, found by walking its bytes
/// independently of the readers under test (uncompressed chunks only).
struct FileLayout {
  std::size_t header_end = 0;  ///< end of the first record (ROS1: the bag header)
  struct Chunk {
    std::size_t pos, end;
    std::uint64_t messages;
  };
  std::vector<Chunk> chunks;
  std::vector<std::size_t> message_ends;   ///< byte after each message record, sorted
  std::vector<std::size_t> length_fields;  ///< offsets of record / field length fields
  [[nodiscard]] std::uint64_t messages_before(std::size_t cut) const {
    return static_cast<std::uint64_t>(
        std::upper_bound(message_ends.begin(), message_ends.end(), cut) - message_ends.begin());
  }
};
using BagLayout = FileLayout;

/// The op code of a ROS1 record header (fields <u32 len><name>=<value>), 0 when absent; adds the
/// offsets of the fields' length prefixes.
inline int ros1_op(const std::vector<char>& b, std::size_t at, std::size_t len,
                   std::vector<std::size_t>* lengths = nullptr) {
  int op = 0;
  for (std::size_t p = at; p + 4 <= at + len;) {
    const std::uint32_t n = le32(b, p);
    if (lengths != nullptr) lengths->push_back(p);
    if (n >= 4 && std::memcmp(b.data() + p + 4, "op=", 3) == 0)
      op = static_cast<unsigned char>(b[p + 7]);
    p += 4 + n;
  }
  return op;
}

/// A ROS1 bag v2.0 with uncompressed chunks.
inline FileLayout bag_layout(const std::vector<char>& b) {
  FileLayout l;
  std::size_t at = 13;
  bool first = true;
  while (at + 8 <= b.size()) {
    const std::uint32_t hl = le32(b, at);
    const std::uint32_t dl = le32(b, at + 4 + hl);
    const std::size_t data = at + 8 + hl, end = data + dl;
    l.length_fields.push_back(at);
    l.length_fields.push_back(at + 4 + hl);
    if (first) l.header_end = end;
    first = false;
    if (ros1_op(b, at + 4, hl, &l.length_fields) == 0x05) {
      FileLayout::Chunk c{at, end, 0};
      for (std::size_t r = data; r < end;) {
        const std::uint32_t rhl = le32(b, r);
        const std::uint32_t rdl = le32(b, r + 4 + rhl);
        const std::size_t rend = r + 8 + rhl + rdl;
        l.length_fields.push_back(r);
        l.length_fields.push_back(r + 4 + rhl);
        if (ros1_op(b, r + 4, rhl, &l.length_fields) == 0x02) {
          l.message_ends.push_back(rend);
          ++c.messages;
        }
        r = rend;
      }
      l.chunks.push_back(c);
    }
    at = end;
  }
  std::sort(l.message_ends.begin(), l.message_ends.end());
  return l;
}

/// An MCAP file with uncompressed chunks (length fields: records, chunk sizes, strings).
inline FileLayout mcap_layout(const std::vector<char>& b) {
  FileLayout l;
  for (std::size_t at = 8; at + 9 <= b.size();) {
    const auto op = static_cast<unsigned char>(b[at]);
    const std::size_t end = at + 9 + le64(b, at + 1);
    l.length_fields.push_back(at + 1);
    if (l.header_end == 0) l.header_end = end;
    if (op == 0x02 || end > b.size()) break;  // the footer
    if (op == 0x06) {  // chunk: 28 fixed bytes, compression string, records length
      const std::uint32_t comp = le32(b, at + 9 + 28);
      l.length_fields.push_back(at + 9 + 16);  // uncompressed size
      l.length_fields.push_back(at + 9 + 28);  // compression string
      l.length_fields.push_back(at + 9 + 32 + comp);
      FileLayout::Chunk c{at, end, 0};
      for (std::size_t r = at + 9 + 28 + 4 + comp + 8; r < end;) {
        const std::size_t rend = r + 9 + le64(b, r + 1);
        l.length_fields.push_back(r + 1);
        if (static_cast<unsigned char>(b[r]) == 0x05) {
          l.message_ends.push_back(rend);
          ++c.messages;
        }
        r = rend;
      }
      l.chunks.push_back(c);
    }
    at = end;
  }
  std::sort(l.message_ends.begin(), l.message_ends.end());
  return l;
}

}  // namespace aquaev::io::test
