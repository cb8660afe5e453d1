# End-to-end: the real pipeline on simulated data. Label "e2e" marks the heavy tests (kept few);
# `ctest -LE e2e` runs everything else. One label per test: gtest_discover_tests cannot pass lists.
aquaev_add_test(test_e2e_smoke SOURCES test_e2e_smoke.cpp
  DEPS aquaev::pipeline aquaev::pipeline_run aquaev::sim_io aquaev::eval
  LABELS e2e TIMEOUT 900)
aquaev_add_test(test_e2e_reinit SOURCES test_e2e_reinit.cpp
  DEPS aquaev::pipeline aquaev::sim_io
  LABELS e2e TIMEOUT 600)
aquaev_add_test(test_e2e_stop SOURCES test_e2e_stop.cpp
  DEPS aquaev::pipeline aquaev::pipeline_run aquaev::sim_io aquaev::eval
  LABELS e2e TIMEOUT 900)
# Issue #16: `aquaev run --serial` twice gives byte-identical trajectory and diagnostics (timing
# columns excluded): two processes on a 2 s smoke bag, with and without the IMU.
aquaev_add_test(test_e2e_determinism SOURCES test_e2e_determinism.cpp
  DEPS aquaev_bench_suite
  LABELS e2e TIMEOUT 300)
target_compile_definitions(test_e2e_determinism PRIVATE AQUAEV_EXE="$<TARGET_FILE:aquaev>")
add_dependencies(test_e2e_determinism aquaev)
# Issue #16: the map an Odometry keeps is bounded (pipeline.map_archive_max_points).
aquaev_add_test(test_e2e_map_bound SOURCES test_e2e_map_bound.cpp
  DEPS aquaev::pipeline aquaev::sim_io
  LABELS e2e TIMEOUT 300)
