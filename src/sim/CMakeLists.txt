# aquaev_sim: the simulator itself (core only). aquaev_sim_io: the dataset writer (bag, TUM, Kalibr,
# info.json, preview PNGs) on top of io.
aquaev_add_library(sim
  SOURCES
    trajectory.cpp
    floor.cpp
    renderer.cpp
    event_camera.cpp
    simulator.cpp
    ideal_tracks.cpp
    robustness.cpp
  DEPS aquaev::core Threads::Threads
)

aquaev_add_library(sim_io
  SOURCES
    dataset_writer.cpp
  DEPS aquaev::sim aquaev::io
  PRIVATE_DEPS ${OpenCV_LIBS} fmt::fmt nlohmann_json::nlohmann_json
)
target_compile_definitions(aquaev_sim_io PRIVATE AQUAEV_SOURCE_DIR="${AQUAEV_SOURCE_DIR}")

# aquaev_sim_ideal_run: the back end on the simulator's ideal tracks (bench backend, tests).
aquaev_add_library(sim_ideal_run
  SOURCES
    ideal_run.cpp
  DEPS aquaev::sim aquaev::backend aquaev::eval
)

# aquaev_sim_track_error: the front end's tracks against ground truth (bench tracks, tests).
aquaev_add_library(sim_track_error
  SOURCES
    track_error.cpp
  DEPS aquaev::sim aquaev::frontend aquaev::representation
)
