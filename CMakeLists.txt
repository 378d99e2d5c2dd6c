cmake_minimum_required(VERSION 3.16)
project(geoflow VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # base_dir makes cached objects reusable between clones at different paths (CI's fresh clone).
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CMAKE_COMMAND}" -E env "CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}"
      "${CCACHE_PROGRAM}")
endif()

option(GEOFLOW_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GEOFLOW_BUILD_BENCH "Build the Google Benchmark programs" ON)
# Sanitizer and fuzz builds live in their own folders (make asan, scripts/fuzz.sh; thread: by hand);
# the normal build sets neither.
set(GEOFLOW_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread")
option(GEOFLOW_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)

include(cmake/Dependencies.cmake)
include(cmake/Sanitizers.cmake)
include(cmake/GeoflowModule.cmake)

enable_testing()

# Modules, bottom of DESIGN.md's dependency table first.
add_subdirectory(src/common)
add_subdirectory(src/geometry)
add_subdirectory(src/camera)
add_subdirectory(src/imu)
add_subdirectory(src/io)
add_subdirectory(src/depth)
add_subdirectory(src/backend)
add_subdirectory(src/features)
add_subdirectory(src/map)
add_subdirectory(src/tracking)
add_subdirectory(src/mapping)
add_subdirectory(src/loop)
add_subdirectory(src/system)
add_subdirectory(src/eval)
add_subdirectory(src/sim)
add_subdirectory(src/app)

if(GEOFLOW_FUZZ)
  add_subdirectory(fuzz)
endif()

if(GEOFLOW_BUILD_BENCH)
  if(TARGET geoflow_app_commands)
    add_subdirectory(bench)
  endif()
endif()
