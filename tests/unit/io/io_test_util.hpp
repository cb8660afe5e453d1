#pragma once
/// Helpers shared by the io tests: temporary folders, the real-data path.

#include <filesystem>
#include <random>
#include <string>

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

/// ../shared/data/<rel> from the repository root (tests run there).
inline std::string shared_data(const std::string& rel) {
  return (std::filesystem::path(AQUAEV_SOURCE_DIR) / ".." / "shared" / "data" / rel).string();
}

}  // namespace aquaev::io::test
