# Finds the libraries AquaEV uses. Required ones fail loudly; optional ones follow AQUAEV_WITH_*.

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc video calib3d imgcodecs features2d)
find_package(Ceres 2 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
if(AQUAEV_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(AQUAEV_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# aquaev_optional(<VAR> <description> <find-command...>): resolves AUTO/ON/OFF into AQUAEV_HAVE_<VAR>.
macro(aquaev_optional var description)
  set(AQUAEV_HAVE_${var} OFF)
  if(NOT AQUAEV_WITH_${var} STREQUAL "OFF")
    cmake_language(CALL ${ARGN})
    if(AQUAEV_FOUND_${var})
      set(AQUAEV_HAVE_${var} ON)
      message(STATUS "AquaEV: ${description}: ON")
    elseif(AQUAEV_WITH_${var} STREQUAL "ON")
      message(FATAL_ERROR "AquaEV: AQUAEV_WITH_${var}=ON but ${description} was not found "
                          "(run scripts/install-deps.sh)")
    else()
      message(STATUS "AquaEV: ${description}: OFF (not found; run scripts/install-deps.sh)")
    endif()
  else()
    message(STATUS "AquaEV: ${description}: OFF (AQUAEV_WITH_${var}=OFF)")
  endif()
endmacro()

function(aquaev_find_rosbag)
  # Debian's ROS CMake configs call Python; they need Debian's interpreter with its modules.
  find_package(rosbag_storage QUIET)
  find_package(roscpp_serialization QUIET)
  find_package(rostime QUIET)
  find_package(roslz4 QUIET)
  if(rosbag_storage_FOUND AND roscpp_serialization_FOUND)
    set(AQUAEV_FOUND_ROSBAG ON PARENT_SCOPE)
    add_library(aquaev_ros_deps INTERFACE)
    target_include_directories(aquaev_ros_deps SYSTEM INTERFACE ${rosbag_storage_INCLUDE_DIRS}
                               ${roscpp_serialization_INCLUDE_DIRS} ${rostime_INCLUDE_DIRS})
    target_link_libraries(aquaev_ros_deps INTERFACE ${rosbag_storage_LIBRARIES}
                          ${roscpp_serialization_LIBRARIES} ${rostime_LIBRARIES})
  endif()
endfunction()

function(aquaev_find_hdf5)
  find_package(HDF5 QUIET COMPONENTS C)
  if(HDF5_FOUND)
    set(AQUAEV_FOUND_HDF5 ON PARENT_SCOPE)
    add_library(aquaev_hdf5_deps INTERFACE)
    target_include_directories(aquaev_hdf5_deps SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
    target_link_libraries(aquaev_hdf5_deps INTERFACE ${HDF5_LIBRARIES})
    target_compile_definitions(aquaev_hdf5_deps INTERFACE ${HDF5_DEFINITIONS})
  endif()
endfunction()

function(aquaev_find_ros)
  # roscpp and topic_tools have self-contained CMake configs. The message packages' configs load
  # genmsg, which needs catkin (not a dependency): their headers are header-only and found
  # directly, as is tf2_ros (its config loads actionlib -> genmsg).
  find_package(roscpp QUIET)
  find_package(topic_tools QUIET)
  find_library(AQUAEV_TF2_ROS_LIBRARY tf2_ros)
  set(missing "")
  foreach(header nav_msgs/Odometry.h nav_msgs/Path.h sensor_msgs/Image.h sensor_msgs/PointCloud2.h
                 geometry_msgs/TransformStamped.h diagnostic_msgs/DiagnosticArray.h
                 tf2_ros/transform_broadcaster.h tf2_ros/static_transform_broadcaster.h
                 tf2_msgs/TFMessage.h
                 topic_tools/shape_shifter.h)
    string(MAKE_C_IDENTIFIER "${header}" id)
    find_path(AQUAEV_ROS_HEADER_${id} "${header}")
    if(NOT AQUAEV_ROS_HEADER_${id})
      list(APPEND missing "${header}")
    endif()
  endforeach()
  if(NOT roscpp_FOUND)
    list(APPEND missing "roscpp")
  endif()
  if(NOT topic_tools_FOUND)
    list(APPEND missing "topic_tools")
  endif()
  if(NOT AQUAEV_TF2_ROS_LIBRARY)
    list(APPEND missing "libtf2_ros")
  endif()
  if(missing)
    message(STATUS "AquaEV: ROS1 node: missing ${missing}")
    return()
  endif()
  set(AQUAEV_FOUND_ROS ON PARENT_SCOPE)
  add_library(aquaev_roscpp_deps INTERFACE)
  target_include_directories(aquaev_roscpp_deps SYSTEM INTERFACE ${roscpp_INCLUDE_DIRS}
                             ${topic_tools_INCLUDE_DIRS})
  target_link_libraries(aquaev_roscpp_deps INTERFACE ${topic_tools_LIBRARIES} ${roscpp_LIBRARIES}
                        ${AQUAEV_TF2_ROS_LIBRARY})
endfunction()

aquaev_optional(ROSBAG "ROS1 bag support (rosbag_storage)" aquaev_find_rosbag)
aquaev_optional(ROS "live ROS1 node (roscpp, topic_tools, tf2_ros, message headers)" aquaev_find_ros)
aquaev_optional(HDF5 "HDF5 event files" aquaev_find_hdf5)
