#pragma once
/// \file The landmarks that have left the estimator's window, kept for the map with a bound: the
/// oldest are dropped (and counted) beyond a capacity, so that memory does not grow with the
/// duration of a run whose map nobody drains (docs/pipeline.md, "Memory over long runs").

#include <cstdint>
#include <deque>
#include <vector>

#include "aquaev/backend/estimator.hpp"

namespace aquaev::pipeline {

/// A bounded first-in-first-out store of archived map points.
class MapArchive {
 public:
  /// `capacity` 0 = unbounded.
  explicit MapArchive(std::size_t capacity) : capacity_(capacity) {}

  /// Appends points; drops the oldest beyond the capacity.
  void add(std::vector<backend::MapPoint>&& points);
  /// Moves every point out (oldest first); the drop count stays.
  [[nodiscard]] std::vector<backend::MapPoint> take();
  /// The points held (oldest first).
  [[nodiscard]] const std::deque<backend::MapPoint>& points() const { return points_; }
  [[nodiscard]] std::size_t size() const { return points_.size(); }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }
  /// Points dropped so far because the archive was full.
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }

 private:
  std::size_t capacity_;
  std::deque<backend::MapPoint> points_;
  std::uint64_t dropped_ = 0;
};

}  // namespace aquaev::pipeline
