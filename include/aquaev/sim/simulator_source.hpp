#pragma once
/// \file The simulator behind the io::EventSource interface: the pipeline reads simulated packets
/// exactly as it reads a bag, without writing files.

#include <memory>
#include <optional>

#include "aquaev/io/event_source.hpp"
#include "aquaev/sim/scenario.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev::sim {

/// An EventSource that runs a Simulator packet by packet (one packet per event message, 60 Hz).
class SimulatorSource final : public io::EventSource {
 public:
  explicit SimulatorSource(const Scenario& scenario)
      : sim_(std::make_unique<Simulator>(scenario)) {}
  std::optional<StereoEventPacket> next() override {
    auto p = sim_->next_packet();
    if (p) {
      stats_.events_left += p->left.size();
      stats_.events_right += p->right.size();
      stats_.imu_samples += p->imu.size();
      stats_.poses += p->ground_truth.size();
    }
    return p;
  }
  [[nodiscard]] io::SourceInfo info() const override {
    io::SourceInfo i;
    i.format = "simulator";
    i.width = sim_->camera(kLeft).width();
    i.height = sim_->camera(kLeft).height();
    i.has_right = i.has_imu = i.has_ground_truth = true;
    i.t_begin_ns = sim_->start_ns();
    i.t_end_ns = sim_->end_ns();
    return i;
  }
  [[nodiscard]] io::SourceStats stats() const override { return stats_; }
  /// The simulator (rig, ground truth, depth) behind the source.
  [[nodiscard]] const Simulator& simulator() const { return *sim_; }

 private:
  std::unique_ptr<Simulator> sim_;
  io::SourceStats stats_;
};

}  // namespace aquaev::sim
