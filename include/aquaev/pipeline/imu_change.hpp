#pragma once
/// \file Whether the IMU shows a change of motion (docs/pipeline.md, "Sparse surfaces").

#include <deque>
#include <optional>
#include <span>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/types.hpp"

namespace aquaev::pipeline {

/// A test on the IMU alone: over two consecutive windows of window_s, do the mean angular rate
/// and the mean specific force differ by more than the sensor's white noise allows? The statistic
/// per sensor is |mean_2 - mean_1|^2 / (2 sigma^2 / n_per_window), sigma^2 = density^2 x rate,
/// compared with a chi-square(3) quantile. Below it for both sensors: "steady" (no change of
/// motion seen). That holds at rest, and equally in a perfectly steady glide or turn, or under a
/// constant acceleration (the test sees changes of the readings), so it can confirm that motion
/// has changed but never that the vehicle is at rest. A real IMU's vibration only makes
/// "changed" more frequent.
class ImuChangeTest {
 public:
  ImuChangeTest(const ImuNoise& noise, double window_s, double chi2_threshold);
  /// Appends samples (in time order) and drops those older than two windows.
  void add(std::span<const ImuSample> samples);
  /// true: the motion changed in the last two windows; false: steady; nullopt: less than two
  /// windows of samples (or fewer than 4 in one), or no positive noise densities and rate.
  [[nodiscard]] std::optional<bool> changed() const;
  void clear() { samples_.clear(); }

 private:
  ImuNoise noise_;
  TimeNs window_ns_;
  double chi2_;
  std::deque<ImuSample> samples_;
};

}  // namespace aquaev::pipeline
