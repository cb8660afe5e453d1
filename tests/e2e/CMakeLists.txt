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
# Issue #16: the map an Odometry keeps is bounded (pipeline.map_archive_max_points).
aquaev_add_test(test_e2e_map_bound SOURCES test_e2e_map_bound.cpp
  DEPS aquaev::pipeline aquaev::sim_io
  LABELS e2e TIMEOUT 300)
