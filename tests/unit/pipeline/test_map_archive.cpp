/// pipeline::MapArchive: the oldest points go beyond the capacity and are counted; take() drains.

#include <gtest/gtest.h>

#include "aquaev/pipeline/map_archive.hpp"

namespace aquaev::pipeline {
namespace {

std::vector<backend::MapPoint> points(std::uint64_t first, std::uint64_t n) {
  std::vector<backend::MapPoint> v;
  for (std::uint64_t i = first; i < first + n; ++i) v.push_back({i, Eigen::Vector3d::Zero(), 1});
  return v;
}

TEST(MapArchive, DropsTheOldestBeyondTheCapacityAndCountsThem) {
  MapArchive a(5);
  a.add(points(0, 3));
  EXPECT_EQ(a.size(), 3u);
  EXPECT_EQ(a.dropped(), 0u);
  a.add(points(3, 4));
  ASSERT_EQ(a.size(), 5u);
  EXPECT_EQ(a.dropped(), 2u);
  EXPECT_EQ(a.points().front().id, 2u);
  EXPECT_EQ(a.points().back().id, 6u);
  a.add(points(7, 20));  // more than the capacity at once
  ASSERT_EQ(a.size(), 5u);
  EXPECT_EQ(a.dropped(), 22u);
  EXPECT_EQ(a.points().front().id, 22u);
}

TEST(MapArchive, TakeDrainsInOrderAndUnboundedKeepsAll) {
  MapArchive a(0);
  a.add(points(0, 1000));
  EXPECT_EQ(a.dropped(), 0u);
  const auto all = a.take();
  ASSERT_EQ(all.size(), 1000u);
  EXPECT_EQ(all.front().id, 0u);
  EXPECT_EQ(all.back().id, 999u);
  EXPECT_EQ(a.size(), 0u);
}

}  // namespace
}  // namespace aquaev::pipeline
