#pragma once
/// \file Each subcommand of the `aquaev` program lives in its own apps/cmd_<name>.cpp and is added
/// to the program by one function declared here.

#include <CLI/CLI.hpp>

namespace aquaev::app {

void add_config_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_inspect_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_tracks_command(CLI::App& app);
void add_tau_curve_command(CLI::App& app);
/// `aquaev bench`: the parent; each kind registers itself with one add_bench_<kind>.
void add_bench_command(CLI::App& app);
void add_bench_representation(CLI::App& bench);
void add_bench_frontend(CLI::App& bench);
void add_bench_backend(CLI::App& bench);
void add_bench_tracks(CLI::App& bench);
void add_bench_suite(CLI::App& bench);
void add_bench_robustness(CLI::App& bench);
void add_bench_cost(CLI::App& bench);
void add_bench_soak(CLI::App& bench);

}  // namespace aquaev::app
