# libFuzzer targets for the binary decoders (configure with -DAQUAEV_BUILD_FUZZERS=ON and
# CMAKE_CXX_COMPILER=clang++; see docs/io.md). With another compiler the same target builds as a
# plain program that runs the inputs given on its command line (for corpus regression runs).
add_executable(fuzz_ros_decoders fuzz_ros_decoders.cpp "${AQUAEV_SOURCE_DIR}/src/io/ros_messages.cpp")
target_include_directories(fuzz_ros_decoders PRIVATE "${AQUAEV_SOURCE_DIR}/include")
target_link_libraries(fuzz_ros_decoders PRIVATE Eigen3::Eigen fmt::fmt)
target_compile_features(fuzz_ros_decoders PRIVATE cxx_std_20)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_definitions(fuzz_ros_decoders PRIVATE AQUAEV_LIBFUZZER=1)
  target_compile_options(fuzz_ros_decoders PRIVATE -fsanitize=fuzzer,address,undefined -g)
  target_link_options(fuzz_ros_decoders PRIVATE -fsanitize=fuzzer,address,undefined)
  message(STATUS "AquaEV: fuzz_ros_decoders is a libFuzzer target")
else()
  message(STATUS "AquaEV: not clang: fuzz_ros_decoders builds as a corpus runner, not a fuzzer")
endif()

# The ROS bag reader (chunk parsing and decompression) on arbitrary files.
add_executable(fuzz_bag_reader fuzz_bag_reader.cpp "${AQUAEV_SOURCE_DIR}/src/io/bag_reader.cpp"
                               "${AQUAEV_SOURCE_DIR}/src/io/decompress.cpp")
target_include_directories(fuzz_bag_reader PRIVATE "${AQUAEV_SOURCE_DIR}/include")
target_link_libraries(fuzz_bag_reader PRIVATE Eigen3::Eigen fmt::fmt)
target_compile_features(fuzz_bag_reader PRIVATE cxx_std_20)
find_package(BZip2 QUIET)
if(BZip2_FOUND)
  target_link_libraries(fuzz_bag_reader PRIVATE BZip2::BZip2)
  target_compile_definitions(fuzz_bag_reader PRIVATE AQUAEV_IO_BZ2=1)
endif()
find_library(AQUAEV_FUZZ_LZ4_LIBRARY lz4)
if(AQUAEV_FUZZ_LZ4_LIBRARY)
  target_link_libraries(fuzz_bag_reader PRIVATE "${AQUAEV_FUZZ_LZ4_LIBRARY}")
  target_compile_definitions(fuzz_bag_reader PRIVATE AQUAEV_IO_LZ4=1)
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_definitions(fuzz_bag_reader PRIVATE AQUAEV_LIBFUZZER=1)
  target_compile_options(fuzz_bag_reader PRIVATE -fsanitize=fuzzer,address,undefined -g)
  target_link_options(fuzz_bag_reader PRIVATE -fsanitize=fuzzer,address,undefined)
endif()

# aquaev_fuzz_target(<name> SOURCES ...): a libFuzzer target built with ASan + UBSan (UB is fatal)
# under clang, the corpus runner otherwise; the io codecs as aquaev_io has them.
function(aquaev_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE "${AQUAEV_SOURCE_DIR}/include")
  target_link_libraries(${name} PRIVATE Eigen3::Eigen fmt::fmt)
  target_compile_features(${name} PRIVATE cxx_std_20)
  aquaev_io_codecs(${name} PRIVATE)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    target_compile_definitions(${name} PRIVATE AQUAEV_LIBFUZZER=1)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined
                                           -fno-sanitize-recover=undefined -g)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endif()
endfunction()

# MCAP files (summary, scan, resync, chunk decompression, CRCs); CDR messages and rosbag2 blobs.
aquaev_fuzz_target(fuzz_mcap_reader SOURCES fuzz_mcap_reader.cpp
  "${AQUAEV_SOURCE_DIR}/src/io/mcap_reader.cpp" "${AQUAEV_SOURCE_DIR}/src/io/decompress.cpp"
  "${AQUAEV_SOURCE_DIR}/src/io/cdr.cpp" "${AQUAEV_SOURCE_DIR}/src/io/ros_messages.cpp")
aquaev_fuzz_target(fuzz_cdr SOURCES fuzz_cdr.cpp "${AQUAEV_SOURCE_DIR}/src/io/cdr.cpp"
  "${AQUAEV_SOURCE_DIR}/src/io/ros_messages.cpp" "${AQUAEV_SOURCE_DIR}/src/io/decompress.cpp")

# The seed corpora in fuzz/corpus/ (a plain program): fuzz_make_seeds fuzz/corpus
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE aquaev::io)
