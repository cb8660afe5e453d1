#pragma once
/// \file The whole configuration: one section per module, each the module's own option struct.
/// config/default.yaml mirrors it; `aquaev config --print` prints the effective values.

#include "aquaev/backend/options.hpp"
#include "aquaev/frontend/options.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/pipeline/live_options.hpp"
#include "aquaev/pipeline/options.hpp"
#include "aquaev/representation/options.hpp"

namespace aquaev::pipeline {

/// Every option of a run, by module. A module receives only its own section.
struct Config {
  io::SourceOptions input;             ///< where the events come from (io/event_source.hpp)
  frontend::FrontendOptions frontend;  ///< tracking and stereo matching (frontend/options.hpp)
  representation::RepresentationOptions representation;  ///< time surface, M(tau), tau control
  backend::BackendOptions backend;  ///< estimator: triangulation, window, IMU (backend/options.hpp)
  PipelineOptions pipeline;         ///< serial mode, frame gating, fixed or adaptive tau
  io::KalibrTolerances calibration;  ///< checks applied when the calibration is loaded
  LiveOptions live;  ///< the live ROS node's queue and overload policy (docs/ros.md)
  template <class V>
  void visit(V& v) {
    v.section("input", input);
    v.section("frontend", frontend);
    v.section("representation", representation);
    v.section("backend", backend);
    v.section("pipeline", pipeline);
    v.section("calibration", calibration);
    v.section("live", live);
  }
  friend bool operator==(const Config&, const Config&) = default;
};

}  // namespace aquaev::pipeline
