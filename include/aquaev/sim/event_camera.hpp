#pragma once
/// \file The event pixel model (ESIM-style): per-pixel reference log intensity, ON/OFF thresholds
/// with per-pixel mismatch, crossing times interpolated linearly between two renders, a refractory
/// period, background-activity noise and hot pixels.

#include <cstdint>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/sim/random.hpp"
#include "aquaev/sim/scenario.hpp"

namespace aquaev::sim {

/// The state of all pixels of one simulated event camera.
class EventCamera {
 public:
  EventCamera(int width, int height, const EventOptions& options, double light_level,
              std::uint64_t seed);

  /// Starts at log image L (row-major) and time t: the references become L, no events.
  void reset(const std::vector<float>& L, TimeNs t);
  /// Advances to log image L at time t (> previous time), appending the threshold crossings
  /// between the two renders to out (ordered per pixel, not globally).
  void step(const std::vector<float>& L, TimeNs t, EventArray& out);
  /// Appends background-activity and hot-pixel events with stamps in (t0, t1].
  void add_noise(TimeNs t0, TimeNs t1, EventArray& out);

  [[nodiscard]] bool initialized() const { return initialized_; }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  /// Per-pixel thresholds and references (row-major), for tests and diagnostics.
  [[nodiscard]] const std::vector<float>& threshold_on() const { return c_on_; }
  [[nodiscard]] const std::vector<float>& threshold_off() const { return c_off_; }
  [[nodiscard]] const std::vector<float>& reference() const { return ref_; }
  [[nodiscard]] const std::vector<std::uint32_t>& hot_pixels() const { return hot_; }
  /// Background-activity rate per pixel after the light-level scaling [Hz].
  [[nodiscard]] double ba_rate_hz() const { return ba_rate_; }

 private:
  int width_, height_;
  EventOptions options_;
  double ba_rate_ = 0;
  TimeNs refractory_ns_ = 0;
  std::vector<float> c_on_, c_off_, ref_, prev_;
  std::vector<TimeNs> last_;
  std::vector<std::uint32_t> hot_;
  std::vector<bool> hot_polarity_;
  Rng noise_rng_;
  TimeNs t_prev_ = 0;
  bool initialized_ = false;
};

/// Sorts events by time (ties by row, column, polarity): the order every reader expects.
void sort_events(EventArray& events);

}  // namespace aquaev::sim
