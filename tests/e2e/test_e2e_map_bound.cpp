/// Issue #16: the map an Odometry keeps is bounded. On the smoke scenario (3 s, in memory) with
/// pipeline.map_archive_max_points = 50, the landmarks that left the window beyond 50 are dropped
/// and counted, map_points() holds at most those 50 plus the window's, and draining with
/// take_archived_map_points() (what `aquaev run` does to stream map.ply) loses nothing.

#include <vector>

#include <gtest/gtest.h>

#include "aquaev/pipeline/odometry.hpp"
#include "aquaev/sim/dataset_writer.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev {
namespace {

TEST(MapBound, ArchiveStaysWithinItsCapacityAndDrainingKeepsEverything) {
  auto scenario = sim::load_scenario("smoke");
  scenario.events.max_pixel_motion_px = 2.0;  // coarser renders: a quarter of the simulation cost
  scenario.events.max_render_interval_ms = 8.0;
  sim::Simulator sim(scenario);
  std::vector<StereoEventPacket> packets;
  while (auto p = sim.next_packet()) packets.push_back(std::move(*p));

  pipeline::Config capped;
  capped.pipeline.serial = true;
  capped.pipeline.map_archive_max_points = 50;
  // A short window, so that keyframes are marginalised (and landmarks leave it) within these 3 s
  // at any frame rate (pipeline.frame_min_flow_px).
  capped.backend.window.size = 5;
  pipeline::Odometry a(capped, sim.rig());
  pipeline::Config unbounded = capped;
  unbounded.pipeline.map_archive_max_points = 0;
  pipeline::Odometry b(unbounded, sim.rig());
  std::size_t drained = 0, max_held = 0;
  for (const auto& p : packets) {
    (void)a.process(p);
    max_held = std::max(max_held, a.archived_map_points());
    (void)b.process(p);
    drained += b.take_archived_map_points().size();
  }
  EXPECT_LE(max_held, 50u);
  EXPECT_EQ(a.archived_map_points(), 50u);
  EXPECT_GT(a.map_points_dropped(), 0u);
  EXPECT_EQ(b.map_points_dropped(), 0u);
  EXPECT_EQ(b.archived_map_points(), 0u);
  // Serial runs on the same packets: the same landmarks left the window in both.
  EXPECT_EQ(drained, a.archived_map_points() + a.map_points_dropped());
  std::printf("smoke 3 s: %zu landmarks left the window; capped run dropped %llu\n", drained,
              static_cast<unsigned long long>(a.map_points_dropped()));
}

}  // namespace
}  // namespace aquaev
