# aquaev_io: every input format behind io::EventSource, the bag writer, the strict YAML reader and
# calibration import. ROS bags are read by our own streaming reader (bag_reader.cpp, always built;
# bz2 / lz4 chunks need libbz2 / liblz4, each optional); the bag writer needs rosbag_storage and
# HDF5 sources need HDF5, each an optional component. AQUAEV_HAVE_ROSBAG (the writer) /
# AQUAEV_HAVE_HDF5 (0 or 1) tell dependants which are in.
set(AQUAEV_IO_SOURCES
  yaml_params.cpp
  ros_messages.cpp
  ros_stream.cpp
  packetizer.cpp
  event_source.cpp
  ecd_source.cpp
  bag_writer.cpp
  bag_reader.cpp
  rosbag_source.cpp
  topic_source.cpp
  decompress.cpp
  cdr.cpp
  mcap_reader.cpp
  rosbag2_reader.cpp
  rosbag2_sqlite.cpp
  rosbag2_source.cpp
  rosbag2_writer.cpp
  prophesee.cpp
  prophesee_raw.cpp
  aedat4.cpp
  aedat4_source.cpp
  camera_file_source.cpp
  imu_csv.cpp
)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/kalibr.cpp")
  list(APPEND AQUAEV_IO_SOURCES kalibr.cpp)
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

# Decompression for the ROS1 bag and MCAP readers (chunks), rosbag2 (zstd messages) and AEDAT4
# (LZ4 / Zstandard packets) (Debian: libbz2-dev, liblz4-dev, libzstd-dev) and rosbag2 SQLite
# storage (libsqlite3-dev), each optional: without one, input that needs it is an InputError that
# names the library. aquaev_io_codecs() is reused by fuzz/CMakeLists.txt.
function(aquaev_io_codecs target scope)
  find_package(BZip2 QUIET)
  find_path(AQUAEV_LZ4_INCLUDE_DIR lz4frame.h)
  find_library(AQUAEV_LZ4_LIBRARY lz4)
  find_path(AQUAEV_ZSTD_INCLUDE_DIR zstd.h)
  find_library(AQUAEV_ZSTD_LIBRARY zstd)
  find_package(SQLite3 QUIET)
  if(BZip2_FOUND)
    target_link_libraries(${target} ${scope} BZip2::BZip2)
    target_compile_definitions(${target} PRIVATE AQUAEV_IO_BZ2=1)
  else()
    message(STATUS "AquaEV: libbz2 not found: bz2-compressed bag chunks are an error")
  endif()
  if(AQUAEV_LZ4_INCLUDE_DIR AND AQUAEV_LZ4_LIBRARY)
    target_include_directories(${target} SYSTEM PRIVATE "${AQUAEV_LZ4_INCLUDE_DIR}")
    target_link_libraries(${target} ${scope} "${AQUAEV_LZ4_LIBRARY}")
    target_compile_definitions(${target} PRIVATE AQUAEV_IO_LZ4=1)
  else()
    message(STATUS "AquaEV: liblz4 not found: lz4-compressed chunks and AEDAT4 files are an error")
  endif()
  if(AQUAEV_ZSTD_INCLUDE_DIR AND AQUAEV_ZSTD_LIBRARY)
    target_include_directories(${target} SYSTEM PRIVATE "${AQUAEV_ZSTD_INCLUDE_DIR}")
    target_link_libraries(${target} ${scope} "${AQUAEV_ZSTD_LIBRARY}")
    target_compile_definitions(${target} PRIVATE AQUAEV_IO_ZSTD=1)
  else()
    message(STATUS
            "AquaEV: libzstd not found: zstd-compressed chunks, messages and AEDAT4 files are an error")
  endif()
  if(SQLite3_FOUND)
    target_link_libraries(${target} ${scope} SQLite::SQLite3)
    target_compile_definitions(${target} PRIVATE AQUAEV_IO_SQLITE=1)
  else()
    message(STATUS "AquaEV: libsqlite3 not found: rosbag2 .db3 storage is an error")
  endif()
endfunction()
aquaev_io_codecs(aquaev_io PRIVATE)
