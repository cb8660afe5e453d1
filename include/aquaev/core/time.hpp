#pragma once
/// \file Conversions between integer nanoseconds and other units.

#include <cmath>
#include <cstdint>

#include "aquaev/core/types.hpp"

namespace aquaev {

inline constexpr TimeNs kNsPerSecond = 1'000'000'000;
inline constexpr TimeNs kNsPerMs = 1'000'000;
inline constexpr TimeNs kNsPerUs = 1'000;

/// Seconds (double) of a duration or a stamp; use for durations or printing only.
constexpr double to_seconds(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }
/// Milliseconds (double) of a duration.
constexpr double to_ms(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-6; }
/// Nanoseconds from seconds, rounded to the nearest integer.
inline TimeNs from_seconds(double s) { return static_cast<TimeNs>(std::llround(s * 1e9)); }
/// Nanoseconds from milliseconds, rounded to the nearest integer.
inline TimeNs from_ms(double ms) { return static_cast<TimeNs>(std::llround(ms * 1e6)); }

}  // namespace aquaev
