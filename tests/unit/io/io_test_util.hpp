#pragma once
/// Helpers shared by the io tests: temporary folders, the real-data path.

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

}  // namespace aquaev::io::test
