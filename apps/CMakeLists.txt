# The `aquaev` program. Each subcommand is one cmd_<name>.cpp registered in main.cpp.
add_executable(aquaev
  main.cpp
  cmd_inspect.cpp
  cmd_config.cpp
  cmd_eval.cpp
  cmd_simulate.cpp
  input_flags.cpp
)
target_link_libraries(aquaev PRIVATE aquaev::pipeline aquaev::io CLI11::CLI11 fmt::fmt)
target_compile_features(aquaev PRIVATE cxx_std_20)
aquaev_set_warnings(aquaev)
target_link_libraries(aquaev PRIVATE aquaev::eval aquaev::eval_plot)
target_link_libraries(aquaev PRIVATE nlohmann_json::nlohmann_json)  # inspect --json
target_link_libraries(aquaev PRIVATE aquaev::sim_io)
target_sources(aquaev PRIVATE cmd_tracks.cpp)  # tracks: the Fig. 7 picture
target_link_libraries(aquaev PRIVATE aquaev::frontend aquaev::representation)
target_sources(aquaev PRIVATE cmd_run.cpp)  # run: the whole system
target_link_libraries(aquaev PRIVATE aquaev::pipeline_run)
target_sources(aquaev PRIVATE cmd_tau_curve.cpp cmd_bench.cpp cmd_bench_representation.cpp)  # tau-curve, bench
target_link_libraries(aquaev PRIVATE aquaev::representation aquaev::viz)
target_sources(aquaev PRIVATE cmd_bench_frontend.cpp cmd_bench_backend.cpp cmd_bench_tracks.cpp)  # bench frontend, backend, tracks
target_link_libraries(aquaev PRIVATE aquaev::frontend_synthetic aquaev::sim_ideal_run aquaev::sim_track_error)
if(AQUAEV_BUILD_TESTS)
  enable_testing()  # so that ctest finds apps/suite's test_bench_suite
endif()
add_subdirectory(suite)  # bench suite: Table I / IV, figures, report.html
target_sources(aquaev PRIVATE cmd_bench_suite.cpp)
target_link_libraries(aquaev PRIVATE aquaev_bench_suite)
target_sources(aquaev PRIVATE cmd_bench_robustness.cpp)  # bench robustness: randomised sequences
target_sources(aquaev PRIVATE cmd_bench_cost.cpp cmd_bench_soak.cpp)  # bench cost, soak: CPU, RSS (docs/performance.md)
