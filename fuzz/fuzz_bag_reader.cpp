/// libFuzzer target for the ROS bag v2.0 reader (aquaev/io/bag_reader.hpp): any file must open and
/// play back or throw InputError; never crash, hang or read out of bounds. The input is written
/// to a temporary file (the reader works on files). Without clang's libFuzzer the same function is
/// driven by a main() over files (regression runs over a corpus of cut and corrupted bags).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/bag_reader.hpp"

namespace {
/// One temporary file per process (mkstemp in the system temp folder), rewritten for every
/// input and removed at exit.
const std::string& scratch_path() {
  // Never destroyed, so the exit handler that removes the file can still read it.
  static const std::string* const path = [] {
    auto* p = new std::string(
        (std::filesystem::temp_directory_path() / "aquaev_fuzz_bag_XXXXXX").string());
    const int fd = mkstemp(p->data());
    if (fd >= 0) close(fd);
    std::atexit([] { std::remove(scratch_path().c_str()); });
    return p;
  }();
  return *path;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream out(scratch_path(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    aquaev::io::BagReader reader(scratch_path());
    aquaev::io::BagMessage m;
    while (reader.next(m)) {
    }
  } catch (const aquaev::InputError&) {
  }
  return 0;
}

#include "corpus_main.hpp"
