# The live ROS node (built with it, label "ros"): message conversions without a master, and the
# node on a simulated bag with its own master per test (docs/ros.md).

# C++17 like the node (ROS1 message headers), so not through aquaev_add_test (C++20).
add_executable(test_ros_convert test_ros_convert.cpp)
target_link_libraries(test_ros_convert PRIVATE aquaev_ros1 GTest::gtest GTest::gtest_main)
aquaev_ros_target(test_ros_convert)
gtest_discover_tests(test_ros_convert WORKING_DIRECTORY "${AQUAEV_SOURCE_DIR}" DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS ros TIMEOUT 60)

# The node live: ROS-free itself (it drives processes). RUN_SERIAL: a 1x run must have the
# machine to itself (ctest runs nothing else meanwhile), or it measures the other tests' load.
add_executable(test_ros_node test_ros_node.cpp)
target_link_libraries(test_ros_node PRIVATE aquaev_ros_harness aquaev::eval aquaev::sim_io
                                            aquaev::io aquaev::pipeline_run
                                            nlohmann_json::nlohmann_json
                                            GTest::gtest GTest::gtest_main)
target_compile_features(test_ros_node PRIVATE cxx_std_20)
target_compile_definitions(test_ros_node PRIVATE
  AQUAEV_SOURCE_DIR="${AQUAEV_SOURCE_DIR}" AQUAEV_BINARY_DIR="${CMAKE_BINARY_DIR}"
  AQUAEV_NODE_PATH="$<TARGET_FILE:aquaev_node>"
  AQUAEV_LISTENER_PATH="$<TARGET_FILE:aquaev_ros_listener>"
  AQUAEV_ROS_PACKAGE_PARENT="${PROJECT_BINARY_DIR}/ros")
aquaev_set_warnings(test_ros_node)
add_dependencies(test_ros_node aquaev_node aquaev_ros_listener)
gtest_discover_tests(test_ros_node WORKING_DIRECTORY "${AQUAEV_SOURCE_DIR}" DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS ros TIMEOUT 300 RUN_SERIAL TRUE)
