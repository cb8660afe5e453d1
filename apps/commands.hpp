#pragma once
/// \file Each subcommand of the `aquaev` program lives in its own apps/cmd_<name>.cpp and is added
/// to the program by one function declared here.

#include <CLI/CLI.hpp>

namespace aquaev::app {

void add_config_command(CLI::App& app);

}  // namespace aquaev::app
