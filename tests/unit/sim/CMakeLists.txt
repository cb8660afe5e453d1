aquaev_add_test(test_sim_simulator SOURCES test_simulator.cpp DEPS aquaev::sim)
aquaev_add_test(test_sim_dataset SOURCES test_dataset.cpp DEPS aquaev::sim_io aquaev::io nlohmann_json::nlohmann_json)
aquaev_add_test(test_sim_track_error SOURCES test_sim_track_error.cpp DEPS aquaev::sim_track_error aquaev::sim_io)
aquaev_add_test(test_sim_motion SOURCES test_sim_motion.cpp DEPS aquaev::sim)
aquaev_add_test(test_sim_robustness SOURCES test_sim_robustness.cpp DEPS aquaev::sim aquaev::io)
# The `aquaev bench robustness` helpers on fake run folders (unit) and the bench end to end on one
# seed of 2 s (label e2e).
aquaev_add_test(test_bench_robustness SOURCES test_bench_robustness.cpp DEPS aquaev_bench_suite)
aquaev_add_test(test_e2e_bench_robustness SOURCES test_e2e_bench_robustness.cpp
  DEPS aquaev_bench_suite nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 600)
target_compile_definitions(test_e2e_bench_robustness PRIVATE AQUAEV_EXE="$<TARGET_FILE:aquaev>")
add_dependencies(test_e2e_bench_robustness aquaev)
