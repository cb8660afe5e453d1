/// libFuzzer target for the text readers: an Event Camera Dataset folder (events.txt, imu.txt,
/// groundtruth.txt) read through its EventSource, and the IMU CSV reader. The input is cut at
/// 0x00 bytes into the files' contents (events, imu, groundtruth, imu.csv), written to a
/// temporary folder; byte 0 picks stereo (left/ + right/) or not. Every input must give packets
/// or an InputError; never crash, hang or read out of bounds.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include <unistd.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/event_source.hpp"

#include "../src/io/imu_csv.hpp"
#include "../src/io/sources.hpp"

namespace fs = std::filesystem;

namespace {
/// One temporary folder per process, removed at exit.
const fs::path& scratch_dir() {
  static const fs::path* const dir = [] {
    std::string t = (fs::temp_directory_path() / "aquaev_fuzz_ecd_XXXXXX").string();
    auto* p = new fs::path(mkdtemp(t.data()) != nullptr ? t : fs::temp_directory_path().string());
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(scratch_dir(), ec);
    });
    return p;
  }();
  return *dir;
}

void put(const fs::path& p, std::string_view s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      .write(s.data(), static_cast<std::streamsize>(s.size()));
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  std::vector<std::string_view> parts;
  std::string_view s(reinterpret_cast<const char*>(data + 1), size - 1);
  while (parts.size() < 3) {
    const std::size_t z = s.find('\0');
    parts.push_back(s.substr(0, z));
    if (z == std::string_view::npos) {
      s = {};
      break;
    }
    s.remove_prefix(z + 1);
  }
  parts.push_back(s);
  parts.resize(4);
  const bool stereo = (data[0] & 1) != 0;
  const fs::path& d = scratch_dir();
  std::error_code ec;
  fs::remove_all(d / "left", ec);
  fs::remove_all(d / "right", ec);
  fs::remove(d / "events.txt", ec);
  if (stereo) {
    put(d / "left" / "events.txt", parts[0]);
    put(d / "right" / "events.txt", parts[0].substr(parts[0].size() / 2));
  } else {
    put(d / "events.txt", parts[0]);
  }
  put(d / "imu.txt", parts[1]);
  put(d / "groundtruth.txt", parts[2]);
  put(d / "imu.csv", parts[3]);
  using namespace aquaev::io;
  try {
    SourceOptions o;
    o.gt_topic = "";
    auto src = detail::open_ecd(d.string(), o);
    while (src->next()) {
    }
  } catch (const aquaev::InputError&) {
  }
  try {
    (void)detail::inspect_ecd(d.string());
  } catch (const aquaev::InputError&) {
  }
  try {
    detail::ImuCsvReader r((d / "imu.csv").string());
    aquaev::ImuSample smp;
    while (r.next(smp)) {
    }
  } catch (const aquaev::InputError&) {
  }
  return 0;
}

#include "corpus_main.hpp"
