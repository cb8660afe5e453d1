#pragma once
/// \file The whole configuration: one section per module, each the module's own option struct.
/// config/default.yaml mirrors it; `aquaev config --print` prints the effective values.

namespace aquaev::pipeline {

/// Every option of a run, by module. A module receives only its own section.
struct Config {
  template <class V>
  void visit(V& /*v*/) {}
  friend bool operator==(const Config&, const Config&) = default;
};

}  // namespace aquaev::pipeline
