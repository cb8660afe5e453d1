#pragma once
/// A simulated sequence kept in memory for the end-to-end tests: every packet and the ground
/// truth every 5 ms.

#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/eval/trajectory.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev::e2e {

inline void simulate_into(sim::Simulator& sim, std::vector<StereoEventPacket>& packets,
                          eval::Trajectory& gt) {
  while (auto p = sim.next_packet()) packets.push_back(std::move(*p));
  for (TimeNs t = sim.start_ns(); t <= sim.end_ns(); t += 5'000'000) gt.push_back(sim.pose_at(t));
}

}  // namespace aquaev::e2e
