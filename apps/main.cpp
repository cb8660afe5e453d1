/// The `aquaev` program: one binary, one subcommand per job (see `aquaev --help`).

#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "aquaev/core/error.hpp"

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "AquaEV: event-camera stereo SLAM for underwater robots.\n"
      "Run `aquaev COMMAND --help` for the options of one command."};
  app.set_version_flag("--version", "aquaev 0.1.0");
  app.require_subcommand(1);
  app.fallthrough(false);

  aquaev::app::add_run_command(app);
  aquaev::app::add_config_command(app);
  aquaev::app::add_inspect_command(app);
  aquaev::app::add_eval_command(app);
  aquaev::app::add_simulate_command(app);
  aquaev::app::add_tracks_command(app);
  aquaev::app::add_tau_curve_command(app);
  aquaev::app::add_bench_command(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;  // bad command line: the same exit code as any other bad input
  } catch (const aquaev::InputError& e) {
    std::fprintf(stderr, "aquaev: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aquaev: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
