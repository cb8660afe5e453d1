#pragma once
/// \file For fuzz targets whose reader works on files: one temporary file per process (mkstemp in
/// the system temp folder, with the suffix the reader may look at), rewritten for every input and
/// removed at exit.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace aquaev::fuzz {

/// Writes the input to the process's scratch file and returns its path. The first call's suffix
/// ("" = none) names the file for the rest of the process.
inline const std::string& write_scratch(const std::uint8_t* data, std::size_t size,
                                        const char* suffix = "") {
  // Never destroyed, so the exit handler that removes the file can still read it.
  static const std::string* const path = [suffix] {
    const std::string tmpl =
        (std::filesystem::temp_directory_path() / "aquaev_fuzz_XXXXXX").string() + suffix;
    auto* p = new std::string(tmpl);
    const int fd = mkstemps(p->data(), static_cast<int>(std::char_traits<char>::length(suffix)));
    if (fd >= 0) close(fd);
    std::atexit([] { std::remove(path->c_str()); });
    return p;
  }();
  std::ofstream out(*path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return *path;
}

}  // namespace aquaev::fuzz
