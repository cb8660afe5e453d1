#pragma once
/// \file Without clang's libFuzzer a fuzz target is built as a program that runs
/// LLVMFuzzerTestOneInput over the files named on its command line (corpus regression runs).
/// Include once, after the target's LLVMFuzzerTestOneInput.

#ifndef AQUAEV_LIBFUZZER
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    std::ifstream in(argv[i], std::ios::binary);
    const std::vector<char> b{std::istreambuf_iterator<char>(in), {}};
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(b.data()), b.size());
  }
  std::printf("ran %d inputs\n", argc - 1);
  return 0;
}
#endif
