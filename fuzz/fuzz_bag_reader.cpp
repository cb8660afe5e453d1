/// libFuzzer target for the ROS bag v2.0 reader (aquaev/io/bag_reader.hpp): any file must open and
/// play back or throw InputError; never crash, hang or read out of bounds. A file without a usable
/// index (most mutations of the index) goes through the linear scan and its resynchronisation
/// after damaged bytes; cut-off chunks through the partial decompression. The input is written
/// to a temporary file (the reader works on files). Without clang's libFuzzer the same function is
/// driven by a main() over files (regression runs over a corpus of cut and corrupted bags).

#include <cstddef>
#include <cstdint>
#include <string>

#include "aquaev/core/error.hpp"
#include "aquaev/io/bag_reader.hpp"

#include "scratch_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = aquaev::fuzz::write_scratch(data, size, ".bag");
  try {
    aquaev::io::BagReader reader(path);
    aquaev::io::BagMessage m;
    while (reader.next(m)) {
    }
    (void)reader.recovery();
  } catch (const aquaev::InputError&) {
  }
  return 0;
}

#include "corpus_main.hpp"
