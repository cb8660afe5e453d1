# aquaev_pipeline: Odometry (no files, no threads but the tau worker it owns).
aquaev_add_library(pipeline
  SOURCES
    odometry.cpp
  DEPS aquaev::core aquaev::representation aquaev::frontend aquaev::backend
)
# aquaev_pipeline_run: whole-input runs that write the run's files (apps and benchmarks use it).
aquaev_add_library(pipeline_run
  SOURCES
    run.cpp
  DEPS aquaev::pipeline aquaev::io aquaev::eval nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt
)
