/// `aquaev bench KIND`: speed and quality figures of one part of the system. Each kind is
/// registered by its own add_bench_<kind>(CLI::App& bench) (declared in commands.hpp, defined in
/// apps/cmd_bench_<kind>.cpp); add one line below per kind.

#include "commands.hpp"

namespace aquaev::app {

void add_bench_command(CLI::App& app) {
  CLI::App* bench = app.add_subcommand(
      "bench", "Benchmarks: timings on one core and quality figures (see `aquaev bench --help`).");
  bench->require_subcommand(1);
  add_bench_representation(*bench);
  add_bench_frontend(*bench);
  add_bench_backend(*bench);
  add_bench_tracks(*bench);
  add_bench_suite(*bench);
  add_bench_robustness(*bench);
  add_bench_cost(*bench);
  add_bench_soak(*bench);
}

}  // namespace aquaev::app
