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
