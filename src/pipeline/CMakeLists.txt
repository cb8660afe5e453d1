# aquaev_pipeline: Odometry (no files, no threads but the tau worker it owns).
aquaev_add_library(pipeline
  SOURCES
    odometry.cpp
    imu_change.cpp
    map_archive.cpp
  DEPS aquaev::core aquaev::representation aquaev::frontend aquaev::backend
)
# aquaev_pipeline_run: whole-input runs that write the run's files (apps and benchmarks use it).
aquaev_add_library(pipeline_run
  SOURCES
    run.cpp
  DEPS aquaev::pipeline aquaev::io aquaev::eval nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt
)
# aquaev_pipeline_live: live operation without ROS (the queue and overload policy, the message
# input through the offline decoders and Packetizer); the ROS node in ros/ is a thin layer on it.
aquaev_add_library(pipeline_live
  SOURCES
    live.cpp
  DEPS aquaev::pipeline aquaev::io nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt
)
# aquaev_pipeline_live_session: a whole live run behind a C++17 header (live_session.hpp), for the
# ROS node, which must be compiled as C++17 (ROS1's message headers are not C++20). C++20 stays a
# private requirement here so that it does not propagate to the node.
add_library(aquaev_pipeline_live_session STATIC live_session.cpp)
add_library(aquaev::pipeline_live_session ALIAS aquaev_pipeline_live_session)
target_compile_features(aquaev_pipeline_live_session PRIVATE cxx_std_20)
set_target_properties(aquaev_pipeline_live_session PROPERTIES CXX_EXTENSIONS OFF
                                                              POSITION_INDEPENDENT_CODE ON)
target_include_directories(aquaev_pipeline_live_session PUBLIC "${AQUAEV_SOURCE_DIR}/include")
target_link_libraries(aquaev_pipeline_live_session
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE aquaev::pipeline_live aquaev::pipeline_run aquaev::viz fmt::fmt)
aquaev_set_warnings(aquaev_pipeline_live_session)
