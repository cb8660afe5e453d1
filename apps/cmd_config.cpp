/// `aquaev config`: load, validate and print the effective configuration.

#include <iostream>

#include "aquaev/core/params.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"
#include "commands.hpp"

namespace aquaev::app {

void add_config_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "config",
      "Validate a configuration file and print the effective configuration (defaults overlaid "
      "with the file). Unknown keys, wrong types and out-of-range values are errors naming the "
      "key path.");
  auto file = std::make_shared<std::string>();
  auto print = std::make_shared<bool>(false);
  cmd->add_option("--config,-c", *file, "YAML configuration file (default: built-in defaults)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--print,-p", *print, "Print the effective configuration as YAML");
  cmd->callback([file, print] {
    pipeline::Config config;
    if (!file->empty()) io::load_yaml_file(*file, config);
    if (*print || file->empty()) {
      params::print_yaml(std::cout, config);
    } else {
      std::cout << *file << ": valid\n";
    }
  });
}

}  // namespace aquaev::app
