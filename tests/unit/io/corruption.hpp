#pragma once
/// Test helpers for the corruption tests of the file readers: drain a file through
/// open_event_source and inspect_input, and seeded truncations / byte flips.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "aquaev/core/error.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "io_test_util.hpp"

namespace aquaev::io::test {

/// What reading one file gave.
struct Outcome {
  bool error = false;  ///< an InputError (what says why)
  std::string what;
  std::uint64_t events = 0, imu = 0;
  SourceStats stats;
  bool inspect_error = false;
};

/// Reads every packet of `path` (and inspects it); InputError is an outcome, anything else
/// propagates (and fails the test).
inline Outcome drain(const std::string& path, const SourceOptions& opt = {}) {
  Outcome o;
  try {
    auto src = open_event_source(path, opt);
    while (auto p = src->next()) {
      o.events += p->left.size() + p->right.size();
      o.imu += p->imu.size();
    }
    o.stats = src->stats();
  } catch (const InputError& e) {
    o.error = true;
    o.what = e.what();
  }
  try {
    (void)inspect_input(path, opt.format);
  } catch (const InputError&) {
    o.inspect_error = true;
  }
  return o;
}

/// `bytes` cut at a seeded random length in [1, size).
inline std::vector<char> truncated(const std::vector<char>& bytes, std::mt19937& rng) {
  return {bytes.begin(),
          bytes.begin() + static_cast<std::ptrdiff_t>(1 + rng() % (bytes.size() - 1))};
}

/// `bytes` with 1..8 seeded random bytes XOR-ed with a non-zero value at positions >= from.
inline std::vector<char> flipped(std::vector<char> bytes, std::mt19937& rng, std::size_t from = 0) {
  const int n = 1 + static_cast<int>(rng() % 8);
  for (int k = 0; k < n; ++k) {
    bytes[from + rng() % (bytes.size() - from)] ^= static_cast<char>(1 + rng() % 255);
  }
  return bytes;
}

}  // namespace aquaev::io::test
