#pragma once
/// \file Internal: a read-only file for the chunked readers (pread at offsets, no stream state).

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include "aquaev/core/error.hpp"

namespace aquaev::io::detail {

class PosixFile {
 public:
  /// Opens a regular file; InputError naming it when it cannot be opened or is not a file.
  explicit PosixFile(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw InputError(fmt::format("{}: cannot open ({})", path, std::strerror(errno)));
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd_);
      throw InputError(fmt::format("{}: not a regular file", path));
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
    ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
  }
  ~PosixFile() { ::close(fd_); }
  PosixFile(const PosixFile&) = delete;
  PosixFile& operator=(const PosixFile&) = delete;

  [[nodiscard]] std::uint64_t size() const { return size_; }

  /// Reads exactly n bytes at off or throws std::runtime_error (a short read: the file ends).
  void read_at(std::uint64_t off, void* dst, std::size_t n) const {
    auto* p = static_cast<std::uint8_t*>(dst);
    while (n > 0) {
      const ssize_t got = ::pread(fd_, p, n, static_cast<off_t>(off));
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) throw std::runtime_error(fmt::format("read error: {}", std::strerror(errno)));
      if (got == 0)
        throw std::runtime_error(fmt::format("the file ends inside a record at byte {}", off));
      p += got;
      off += static_cast<std::uint64_t>(got);
      n -= static_cast<std::size_t>(got);
    }
  }

 private:
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

/// Reads through a window of a file, for scans over many small records (one pread per block).
class FileWindow {
 public:
  explicit FileWindow(const PosixFile& f, std::size_t block = 1 << 20) : f_(f), block_(block) {}
  /// The n bytes at off (throws when the file has fewer); valid until the next call.
  std::span<const std::uint8_t> get(std::uint64_t off, std::size_t n) {
    if (off < lo_ || off - lo_ > buf_.size() || buf_.size() - (off - lo_) < n) {
      if (off > f_.size() || f_.size() - off < n)
        throw std::runtime_error(fmt::format("the file ends inside a record at byte {}", off));
      const auto len =
          static_cast<std::size_t>(std::min<std::uint64_t>(std::max(block_, n), f_.size() - off));
      buf_.resize(len);
      f_.read_at(off, buf_.data(), len);
      lo_ = off;
    }
    return {buf_.data() + (off - lo_), n};
  }

 private:
  const PosixFile& f_;
  std::size_t block_;
  std::uint64_t lo_ = 0;
  std::vector<std::uint8_t> buf_;
};

}  // namespace aquaev::io::detail
