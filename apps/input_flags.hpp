#pragma once
/// \file Command-line flags that override the `input:` section of the configuration, shared by
/// every command that reads an input (run, tau-curve, tracks), so that a recording can be read
/// without a YAML file just to name its topics or its second file.

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "aquaev/io/event_source.hpp"

namespace aquaev::app {

/// The values and whether each was given.
struct InputFlags {
  std::string format, left_topic, right_topic, imu_topic, right_input, imu_csv;
  std::int64_t right_offset_ns = 0;
  CLI::Option *o_format = nullptr, *o_left = nullptr, *o_right = nullptr, *o_imu = nullptr,
              *o_right_input = nullptr, *o_offset = nullptr, *o_imu_csv = nullptr;
};

/// Adds --format, --left-topic, --right-topic, --imu-topic, --input-right, --right-offset-ns,
/// --imu-csv to `cmd`.
void add_input_flags(CLI::App& cmd, InputFlags& f);
/// Overrides the options with the flags that were given.
void apply_input_flags(const InputFlags& f, io::SourceOptions& o);

}  // namespace aquaev::app
