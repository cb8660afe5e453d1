# libFuzzer targets for the binary and text decoders (configure with -DAQUAEV_BUILD_FUZZERS=ON and
# CMAKE_CXX_COMPILER=clang++; see docs/io.md). With another compiler the same targets build as
# plain programs that run the inputs given on their command line (for corpus regression runs).
# Seeds: fuzz/corpus/<target without "fuzz_">/.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(STATUS "AquaEV: the fuzz targets are libFuzzer targets")
else()
  message(STATUS "AquaEV: not clang: the fuzz targets build as corpus runners, not fuzzers")
endif()

# aquaev_fuzz_target(<name> SOURCES ... [LIBS ...]): <name>.cpp over the io sources it names, a
# libFuzzer target built with ASan + UBSan (UB is fatal) under clang, the corpus runner otherwise;
# the io codecs (bz2, lz4, zstd, SQLite) as aquaev_io has them.
function(aquaev_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE "${AQUAEV_SOURCE_DIR}/include")
  target_link_libraries(${name} PRIVATE Eigen3::Eigen fmt::fmt ${ARG_LIBS})
  target_compile_features(${name} PRIVATE cxx_std_20)
  aquaev_io_codecs(${name} PRIVATE)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    target_compile_definitions(${name} PRIVATE AQUAEV_LIBFUZZER=1)
    # -fno-sanitize-recover: undefined behaviour stops the run like a crash
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined
                                           -fno-sanitize-recover=undefined -g)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endif()
endfunction()
set(AQUAEV_IO_DIR "${AQUAEV_SOURCE_DIR}/src/io")

# ROS1 messages and EventPacket payloads (every encoding).
aquaev_fuzz_target(fuzz_ros_decoders SOURCES "${AQUAEV_IO_DIR}/ros_messages.cpp"
                                             "${AQUAEV_IO_DIR}/prophesee.cpp")

# The ROS bag reader (chunk parsing and decompression, the unindexed scan) on arbitrary files.
aquaev_fuzz_target(fuzz_bag_reader SOURCES "${AQUAEV_IO_DIR}/bag_reader.cpp"
                                           "${AQUAEV_IO_DIR}/decompress.cpp")

# MCAP files (summary, scan, resync, chunk decompression, CRCs); CDR messages and rosbag2 blobs.
aquaev_fuzz_target(fuzz_mcap_reader
                   SOURCES "${AQUAEV_IO_DIR}/mcap_reader.cpp" "${AQUAEV_IO_DIR}/decompress.cpp"
                           "${AQUAEV_IO_DIR}/cdr.cpp" "${AQUAEV_IO_DIR}/ros_messages.cpp"
                           "${AQUAEV_IO_DIR}/prophesee.cpp")
aquaev_fuzz_target(fuzz_cdr
                   SOURCES "${AQUAEV_IO_DIR}/cdr.cpp" "${AQUAEV_IO_DIR}/ros_messages.cpp"
                           "${AQUAEV_IO_DIR}/prophesee.cpp" "${AQUAEV_IO_DIR}/decompress.cpp")

# Prophesee EVT 2.0 / 2.1 / 3.0 words and the RAW header.
aquaev_fuzz_target(fuzz_evt SOURCES "${AQUAEV_IO_DIR}/prophesee.cpp")

# AEDAT 4.0: whole files (LZ4 / Zstandard packets), packet bodies, the infoNode XML.
aquaev_fuzz_target(fuzz_aedat4 SOURCES "${AQUAEV_IO_DIR}/aedat4.cpp")

# Text: Event Camera Dataset folders and the IMU CSV.
aquaev_fuzz_target(fuzz_ecd
                   SOURCES "${AQUAEV_IO_DIR}/ecd_source.cpp" "${AQUAEV_IO_DIR}/packetizer.cpp"
                           "${AQUAEV_IO_DIR}/imu_csv.cpp"
                   LIBS aquaev::core)

# The seed corpora in fuzz/corpus/ (a plain program): `fuzz_make_seeds fuzz/corpus` rewrites the
# seeds (our writers' recordings and the test encoders and writer of tests/unit/io).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE "${AQUAEV_SOURCE_DIR}/tests/unit/io")
target_link_libraries(fuzz_make_seeds PRIVATE aquaev::io)
aquaev_io_codecs(fuzz_make_seeds PRIVATE)
