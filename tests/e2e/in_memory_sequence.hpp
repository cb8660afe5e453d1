#pragma once
/// A simulated sequence kept in memory for the end-to-end tests: every packet and the ground
/// truth every 5 ms.

#include <algorithm>
#include <cstddef>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/eval/trajectory.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev::e2e {

/// The longest time between consecutive poses [s] (0 with fewer than two).
inline double largest_gap_s(const eval::Trajectory& poses) {
  double gap = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    gap = std::max(gap, static_cast<double>(poses[i].t_ns - poses[i - 1].t_ns) * 1e-9);
  }
  return gap;
}

/// What a run's poses must cover since the frame rate follows the image motion
/// (pipeline.frame_min_flow_px): no gap longer than frame_max_interval_s plus one packet.
inline double max_pose_gap_s(const std::vector<StereoEventPacket>& packets,
                             double frame_max_interval_s) {
  const double period_s =
      packets.size() >= 2 ? static_cast<double>(packets[1].t_ref_ns - packets[0].t_ref_ns) * 1e-9
                          : 0.0;
  return frame_max_interval_s + period_s + 1e-6;
}

inline void simulate_into(sim::Simulator& sim, std::vector<StereoEventPacket>& packets,
                          eval::Trajectory& gt) {
  while (auto p = sim.next_packet()) packets.push_back(std::move(*p));
  for (TimeNs t = sim.start_ns(); t <= sim.end_ns(); t += 5'000'000) gt.push_back(sim.pose_at(t));
}

}  // namespace aquaev::e2e
