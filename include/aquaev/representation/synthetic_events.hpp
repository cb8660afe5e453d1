#pragma once
/// \file A deterministic moving-texture event generator (ESIM-like thresholding of log intensity)
/// for the representation module's tests, benchmarks and `aquaev tau-curve --simulate`.

#include <cstdint>

#include "aquaev/core/types.hpp"

namespace aquaev::representation {

/// A textured plane (random stones: ellipses and rectangles of random grey level, slightly
/// blurred) translating across a sensor at constant image velocity.
struct MovingTextureOptions {
  int width = 346, height = 260;
  double vx_px_per_ms = 0.3;  ///< image velocity of the texture [px/ms]
  double vy_px_per_ms = 0.1;
  double duration_ms = 100.0;
  double contrast = 0.25;        ///< mean log-intensity threshold C
  double contrast_sigma = 0.03;  ///< per-pixel threshold spread (fixed pattern)
  double refractory_us = 50.0;   ///< minimum time between two events of a pixel
  double noise_rate_hz = 0.5;    ///< uniform background events per pixel and second
  double stone_size_px = 14.0;   ///< typical texture element size
  double max_step_px = 0.5;      ///< largest texture motion between two intensity samples
  std::uint64_t seed = 1;
  TimeNs t0_ns = 0;  ///< time of the first intensity sample
};

/// Events of the whole duration, sorted by time.
EventArray generate_moving_texture(const MovingTextureOptions& options);

}  // namespace aquaev::representation
