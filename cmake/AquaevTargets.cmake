# Helpers that give every AquaEV target the same language level, warnings and include layout.

if(NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(AQUAEV_CCACHE ccache)
  if(AQUAEV_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${AQUAEV_CCACHE}" CACHE STRING "Compiler launcher" FORCE)
    message(STATUS "AquaEV: compiling through ccache (${AQUAEV_CCACHE})")
  endif()
endif()

# aquaev_set_warnings(<target>): the one place warnings are chosen.
function(aquaev_set_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                             -Wcast-align -Woverloaded-virtual -Wnull-dereference)
    if(AQUAEV_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()

# aquaev_add_library(<module> SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# Defines aquaev_<module> (alias aquaev::<module>) with rooted includes (aquaev/<module>/...).
function(aquaev_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target aquaev_${module})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(aquaev::${module} ALIAS ${target})
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC "${AQUAEV_SOURCE_DIR}/include")
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  aquaev_set_warnings(${target})
endfunction()

# aquaev_add_test(<name> SOURCES ... DEPS ... [LABELS label] [TIMEOUT s])  (one label: unit or e2e)
# One GoogleTest executable, its cases registered with ctest one by one.
function(aquaev_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_compile_definitions(${name} PRIVATE AQUAEV_SOURCE_DIR="${AQUAEV_SOURCE_DIR}"
                                             AQUAEV_BINARY_DIR="${CMAKE_BINARY_DIR}")
  aquaev_set_warnings(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY "${AQUAEV_SOURCE_DIR}" DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT})
endfunction()

# aquaev_add_bench(<name> SOURCES ... DEPS ...): a Google Benchmark program in bench/.
function(aquaev_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_compile_definitions(${name} PRIVATE AQUAEV_SOURCE_DIR="${AQUAEV_SOURCE_DIR}")
  aquaev_set_warnings(${name})
endfunction()
