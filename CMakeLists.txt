cmake_minimum_required(VERSION 3.22)
project(aquaev VERSION 0.1.0 DESCRIPTION "Event-camera stereo SLAM for underwater robots" LANGUAGES C CXX)

# ---- Options -------------------------------------------------------------------------------------
# Optional components: AUTO turns them on when the package is found and off (with a message) otherwise;
# ON makes a missing package an error; OFF skips the search.
set(AQUAEV_WITH_ROSBAG AUTO CACHE STRING "ROS1 bag reading/writing through rosbag_storage (AUTO|ON|OFF)")
set(AQUAEV_WITH_HDF5 AUTO CACHE STRING "HDF5 event files (DSEC, TUM-VIE, MVSEC) (AUTO|ON|OFF)")
set(AQUAEV_WITH_ROS AUTO CACHE STRING "The live ROS1 node aquaev_node (roscpp; AUTO|ON|OFF)")
set_property(CACHE AQUAEV_WITH_ROSBAG PROPERTY STRINGS AUTO ON OFF)
set_property(CACHE AQUAEV_WITH_HDF5 PROPERTY STRINGS AUTO ON OFF)
set_property(CACHE AQUAEV_WITH_ROS PROPERTY STRINGS AUTO ON OFF)
option(AQUAEV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(AQUAEV_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(AQUAEV_BUILD_FUZZERS "Build libFuzzer targets for the binary decoders (needs clang)" OFF)
option(AQUAEV_WERROR "Treat compiler warnings as errors" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(AquaevTargets)
include(AquaevDependencies)

set(AQUAEV_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ---- Modules (dependencies run one way: apps -> pipeline -> backend/frontend/representation -> core;
#      io, sim, eval -> core) -----------------------------------------------------------------------
set(AQUAEV_MODULES core viz io eval representation frontend backend sim pipeline)
foreach(module IN LISTS AQUAEV_MODULES)
  add_subdirectory(src/${module})
endforeach()
add_subdirectory(apps)
if(AQUAEV_HAVE_ROS)
  add_subdirectory(ros)  # aquaev_node and its ROS package folder (docs/ros.md)
endif()

if(AQUAEV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AQUAEV_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(AQUAEV_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
