# The `aquaev` program. Each subcommand is one cmd_<name>.cpp registered in main.cpp.
add_executable(aquaev
  main.cpp
  cmd_config.cpp
)
target_link_libraries(aquaev PRIVATE aquaev::pipeline aquaev::io CLI11::CLI11 fmt::fmt)
target_compile_features(aquaev PRIVATE cxx_std_20)
aquaev_set_warnings(aquaev)
