# Google Benchmark programs; speed targets are checked here, never in unit tests.
aquaev_add_bench(bench_frontend SOURCES bench_frontend.cpp DEPS aquaev::frontend aquaev::frontend_synthetic)
aquaev_add_bench(bench_sim SOURCES bench_sim.cpp DEPS aquaev::sim_io)
aquaev_add_bench(bench_io SOURCES bench_io.cpp DEPS aquaev::io fmt::fmt)
# bench_io writes RAW / AEDAT4 files with the test encoders (tests/unit/io; LZ4 / Zstandard).
target_include_directories(bench_io PRIVATE "${AQUAEV_SOURCE_DIR}/tests/unit/io")
aquaev_io_codecs(bench_io PRIVATE)
# and HDF5 event files with the HDF5 C API (when the io library reads them).
if(TARGET aquaev_hdf5_deps)
  target_link_libraries(bench_io PRIVATE aquaev_hdf5_deps)
endif()
aquaev_add_bench(bench_backend SOURCES bench_backend.cpp DEPS aquaev::backend)
target_include_directories(bench_backend PRIVATE "${AQUAEV_SOURCE_DIR}/tests/unit/backend")
aquaev_add_bench(bench_representation SOURCES bench_representation.cpp DEPS aquaev::representation)
aquaev_add_bench(bench_camera SOURCES bench_camera.cpp DEPS aquaev::core)
