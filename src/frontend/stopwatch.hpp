#pragma once
/// \file A monotonic stopwatch for the timings the front end returns in its stats (private).

#include <chrono>

namespace aquaev::frontend::detail {

/// Milliseconds since construction or the last lap().
class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  /// Elapsed time [ms] since the last lap (or construction); restarts.
  double lap() {
    const auto t = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(t - t0_).count();
    t0_ = t;
    return ms;
  }

 private:
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace aquaev::frontend::detail
