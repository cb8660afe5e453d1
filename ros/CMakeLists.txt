# The live ROS1 node (built when AQUAEV_HAVE_ROS; docs/ros.md). The build tree holds a ROS package
# folder, <build>/ros/aquaev/ (package.xml, aquaev.launch, aquaev.rviz and the aquaev_node
# program), so that with <build>/ros on ROS_PACKAGE_PATH (`source <build>/ros/setup.bash`)
# `roslaunch aquaev aquaev.launch` finds the node. No catkin involved.
set(AQUAEV_ROS_PACKAGE_DIR "${CMAKE_CURRENT_BINARY_DIR}/aquaev")

# Everything that includes ROS headers is C++17: Debian's ROS1 message headers use
# std::allocator<void>::rebind, which C++20 removed. The pipeline is reached through the C++17
# header aquaev/pipeline/live_session.hpp (aquaev::pipeline_live_session), which keeps its C++20
# requirement private.
function(aquaev_ros_target target)
  set_target_properties(${target} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
                                             CXX_EXTENSIONS OFF)
  aquaev_set_warnings(${target})
endfunction()

# The node's pieces (conversions, parameters, the node) as a library so tests can link them.
add_library(aquaev_ros1 STATIC convert.cpp node_params.cpp node.cpp)
target_include_directories(aquaev_ros1 PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(aquaev_ros1 PUBLIC aquaev::pipeline_live_session aquaev_roscpp_deps
                                  PRIVATE fmt::fmt)
aquaev_ros_target(aquaev_ros1)

add_executable(aquaev_node main.cpp)
target_link_libraries(aquaev_node PRIVATE aquaev_ros1)
aquaev_ros_target(aquaev_node)
set_target_properties(aquaev_node PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${AQUAEV_ROS_PACKAGE_DIR}")
foreach(file package.xml aquaev.launch aquaev.rviz)
  configure_file(${file} "${AQUAEV_ROS_PACKAGE_DIR}/${file}" COPYONLY)
endforeach()
configure_file(setup.bash.in "${CMAKE_CURRENT_BINARY_DIR}/setup.bash" @ONLY)

# Process helpers for the ROS tests and the latency bench: a master on a free port, children in
# their own process group that are always stopped (ROS-free itself).
add_library(aquaev_ros_harness STATIC harness.cpp)
target_compile_features(aquaev_ros_harness PUBLIC cxx_std_20)
target_include_directories(aquaev_ros_harness PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(aquaev_ros_harness PRIVATE fmt::fmt)
aquaev_set_warnings(aquaev_ros_harness)

# aquaev_ros_listener: subscribes to every output and writes what it received (tests, bench --view).
add_executable(aquaev_ros_listener listener.cpp)
target_link_libraries(aquaev_ros_listener PRIVATE aquaev_roscpp_deps nlohmann_json::nlohmann_json)
aquaev_ros_target(aquaev_ros_listener)

# aquaev_node_bench: event-to-pose latency of the node on a bag played at a given rate.
add_executable(aquaev_node_bench bench_latency.cpp)
target_link_libraries(aquaev_node_bench PRIVATE aquaev_ros_harness CLI11::CLI11 fmt::fmt
                                                nlohmann_json::nlohmann_json)
target_compile_definitions(aquaev_node_bench PRIVATE
  AQUAEV_NODE_PATH="$<TARGET_FILE:aquaev_node>"
  AQUAEV_LISTENER_PATH="$<TARGET_FILE:aquaev_ros_listener>"
  AQUAEV_ROS_PACKAGE_PARENT="${CMAKE_CURRENT_BINARY_DIR}")
aquaev_set_warnings(aquaev_node_bench)
add_dependencies(aquaev_node_bench aquaev_node aquaev_ros_listener)
