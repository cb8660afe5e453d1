# aquaev_io: every input format behind io::EventSource, the bag writer, the strict YAML reader and
# calibration import. ROS bag and HDF5 sources compile only when their optional component is on;
# AQUAEV_HAVE_ROSBAG / AQUAEV_HAVE_HDF5 (0 or 1) tell dependants which are in.
set(AQUAEV_IO_SOURCES
  yaml_params.cpp
  ros_messages.cpp
  packetizer.cpp
  event_source.cpp
  ecd_source.cpp
  bag_writer.cpp
)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/kalibr.cpp")
  list(APPEND AQUAEV_IO_SOURCES kalibr.cpp)
endif()
if(AQUAEV_HAVE_ROSBAG)
  list(APPEND AQUAEV_IO_SOURCES rosbag_source.cpp)
endif()
if(AQUAEV_HAVE_HDF5 AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/hdf5_source.cpp")
  list(APPEND AQUAEV_IO_SOURCES hdf5_source.cpp)
  set(AQUAEV_IO_HDF5 1)
else()
  set(AQUAEV_IO_HDF5 0)
endif()

aquaev_add_library(io
  SOURCES ${AQUAEV_IO_SOURCES}
  DEPS aquaev::core
  PRIVATE_DEPS yaml-cpp fmt::fmt
)
if(AQUAEV_HAVE_ROSBAG)
  target_link_libraries(aquaev_io PRIVATE aquaev_ros_deps)
  target_compile_definitions(aquaev_io PUBLIC AQUAEV_HAVE_ROSBAG=1)
else()
  target_compile_definitions(aquaev_io PUBLIC AQUAEV_HAVE_ROSBAG=0)
endif()
if(AQUAEV_IO_HDF5)
  target_link_libraries(aquaev_io PRIVATE aquaev_hdf5_deps)
endif()
target_compile_definitions(aquaev_io PUBLIC AQUAEV_HAVE_HDF5=${AQUAEV_IO_HDF5})
