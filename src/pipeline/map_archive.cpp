#include "aquaev/pipeline/map_archive.hpp"

#include <iterator>

namespace aquaev::pipeline {

void MapArchive::add(std::vector<backend::MapPoint>&& points) {
  points_.insert(points_.end(), std::make_move_iterator(points.begin()),
                 std::make_move_iterator(points.end()));
  if (capacity_ == 0 || points_.size() <= capacity_) return;
  const std::size_t excess = points_.size() - capacity_;
  points_.erase(points_.begin(), points_.begin() + static_cast<std::ptrdiff_t>(excess));
  dropped_ += excess;
}

std::vector<backend::MapPoint> MapArchive::take() {
  std::vector<backend::MapPoint> out(std::make_move_iterator(points_.begin()),
                                     std::make_move_iterator(points_.end()));
  points_.clear();
  points_.shrink_to_fit();
  return out;
}

}  // namespace aquaev::pipeline
