/// The factory: picks the reader from the input's content (or SourceOptions::format).

#include "aquaev/io/event_source.hpp"

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/inspect.hpp"
#include "aquaev/io/prophesee.hpp"

#include "sources.hpp"

namespace aquaev::io {

namespace fs = std::filesystem;

namespace {

bool ecd_folder(const fs::path& p) {
  return fs::is_regular_file(p / "events.txt") || (fs::is_regular_file(p / "left" / "events.txt"));
}

/// A rosbag2 folder: metadata.yaml, or (a recording never closed) .mcap / .db3 files.
bool rosbag2_folder(const fs::path& p) {
  std::error_code ec;
  if (fs::is_regular_file(p / "metadata.yaml", ec)) return true;
  for (const auto& e : fs::directory_iterator(p, ec)) {
    const auto ext = e.path().extension();
    if (ext == ".mcap" || ext == ".db3") return true;
  }
  return false;
}

/// A Prophesee RAW header: "% " lines with an `evt` or `format` key.
bool raw_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(1 << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  if (head.rfind("% ", 0) != 0) return false;
  const std::size_t end = head.find("\n% end");
  const std::string_view h = std::string_view(head).substr(0, end);
  return h.find("\n% evt ") != std::string_view::npos || h.rfind("% evt ", 0) == 0 ||
         h.find("\n% format ") != std::string_view::npos || h.rfind("% format ", 0) == 0;
}

[[noreturn, maybe_unused]] void not_built(const std::string& path, const char* what) {
  throw InputError(
      fmt::format("{}: {} input needs AquaEV built with {} support", path, what, what));
}

}  // namespace

const std::vector<std::string>& input_formats() {
  static const std::vector<std::string> formats = {"auto", "rosbag", "rosbag2", "ecd",
                                                   "hdf5", "raw",    "aedat4"};
  return formats;
}

std::string detect_format(const std::string& path) {
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    if (ecd_folder(p)) return "ecd";
    if (rosbag2_folder(p)) return "rosbag2";
    throw InputError(fmt::format(
        "{}: a folder without events.txt (nor left/events.txt) and without metadata.yaml / "
        ".mcap / .db3 files: neither an Event Camera Dataset folder nor a rosbag2 folder",
        path));
  }
  if (!fs::is_regular_file(p, ec))
    throw InputError(fmt::format("{}: no such file or folder", path));
  std::ifstream in(path, std::ios::binary);
  if (p.filename() == "metadata.yaml") return "rosbag2";
  std::array<char, 16> head{};
  in.read(head.data(), head.size());
  const auto n = static_cast<std::size_t>(in.gcount());
  if (n >= 13 && std::memcmp(head.data(), "#ROSBAG V2.0\n", 13) == 0) return "rosbag";
  static constexpr unsigned char kHdf5[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (n >= 8 && std::memcmp(head.data(), kHdf5, 8) == 0) return "hdf5";
  if (n >= 8 && std::memcmp(head.data(), "\x89MCAP0\r\n", 8) == 0) return "rosbag2";
  if (n >= 16 && std::memcmp(head.data(), "SQLite format 3", 16) == 0) return "rosbag2";
  if (n >= 12 && std::memcmp(head.data(), "#!AER-DAT4.0", 12) == 0) return "aedat4";
  if (n >= 9 && std::memcmp(head.data(), "#!AER-DAT", 9) == 0) {
    throw InputError(fmt::format("{}: AEDAT version {} is not supported (only AEDAT 4.0)", path,
                                 std::string(head.data() + 9, std::min<std::size_t>(n - 9, 3))));
  }
  if (n >= 2 && head[0] == '%' && head[1] == ' ' && raw_header(path)) return "raw";
  if (n >= 9 && std::memcmp(head.data(), "#ROSBAG V", 9) == 0) {
    throw InputError(fmt::format("{}: ROS bag version {} is not supported (only V2.0)", path,
                                 std::string(head.data() + 9, 3)));
  }
  throw InputError(fmt::format(
      "{}: unknown input format (not a ROS1 bag, a rosbag2 file or folder, an HDF5, Prophesee RAW "
      "or AEDAT4 file, or an Event Camera Dataset folder)",
      path));
}

std::unique_ptr<EventSource> open_event_source(const std::string& path,
                                               const SourceOptions& options) {
  const std::string format = options.format == "auto" ? detect_format(path) : options.format;
  if (format == "raw" || format == "aedat4")
    return detail::open_camera_files(path, format, options);
  if (!options.right_file.empty() || !options.imu_file.empty()) {
    throw InputError(fmt::format(
        "{}: input.right_file / input.imu_file apply to Prophesee RAW and AEDAT4 inputs, not {} "
        "(DSEC/TUM-VIE HDF5: input.right_topic names the right file)",
        path, format));
  }
  if (format == "rosbag") return detail::open_rosbag(path, options);
  if (format == "rosbag2") return detail::open_rosbag2(path, options);
  if (format == "ecd") return detail::open_ecd(path, options);
  if (format == "hdf5") {
#if AQUAEV_HAVE_HDF5
    return detail::open_hdf5(path, options);
#else
    not_built(path, "HDF5");
#endif
  }
  throw InputError(fmt::format("input.format: unknown format '{}' ({})", format,
                               fmt::join(input_formats(), ", ")));
}

InputSummary inspect_input(const std::string& path, const std::string& format_in) {
  const std::string format = format_in == "auto" ? detect_format(path) : format_in;
  if (format == "rosbag") return detail::inspect_rosbag(path);
  if (format == "rosbag2") return detail::inspect_rosbag2(path);
  if (format == "ecd") return detail::inspect_ecd(path);
  if (format == "raw") return detail::inspect_raw(path);
  if (format == "aedat4") return detail::inspect_aedat4(path);
  if (format == "hdf5") {
#if AQUAEV_HAVE_HDF5
    return detail::inspect_hdf5(path);
#else
    not_built(path, "HDF5");
#endif
  }
  throw InputError(
      fmt::format("unknown format '{}' ({})", format, fmt::join(input_formats(), ", ")));
}

}  // namespace aquaev::io
