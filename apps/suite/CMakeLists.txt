# `aquaev bench suite` and `aquaev bench robustness` helpers (tables, run folders, child
# processes), kept in a library so that their tests can check them on fake run folders without
# running anything.
add_library(aquaev_bench_suite STATIC suite.cpp runner.cpp robustness.cpp cost.cpp)
target_include_directories(aquaev_bench_suite PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/..")
target_link_libraries(aquaev_bench_suite PUBLIC aquaev::core nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt)
target_compile_features(aquaev_bench_suite PUBLIC cxx_std_20)
aquaev_set_warnings(aquaev_bench_suite)

if(AQUAEV_BUILD_TESTS)
  aquaev_add_test(test_bench_suite
    SOURCES "${AQUAEV_SOURCE_DIR}/tests/unit/bench_suite/test_bench_suite.cpp"
    DEPS aquaev_bench_suite aquaev::io aquaev::pipeline)

  aquaev_add_test(test_bench_cost
    SOURCES "${AQUAEV_SOURCE_DIR}/tests/unit/bench_suite/test_bench_cost.cpp"
    DEPS aquaev_bench_suite)

  # End to end (label e2e): the suite on the smoke scenario, 2 s, two configurations.
  aquaev_add_test(test_e2e_bench_suite
    SOURCES "${AQUAEV_SOURCE_DIR}/tests/e2e/test_e2e_bench_suite.cpp"
    DEPS aquaev_bench_suite
    LABELS e2e TIMEOUT 600)
  target_compile_definitions(test_e2e_bench_suite PRIVATE AQUAEV_EXE="$<TARGET_FILE:aquaev>")
  add_dependencies(test_e2e_bench_suite aquaev)
endif()
