cmake_minimum_required(VERSION 3.25)
project(sightline VERSION 0.1.0 LANGUAGES C CXX)

# ---------------------------------------------------------------------------
# Build settings shared by every module.
# ---------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Line tables only (-g1) in RelWithDebInfo: enough for perf, gdb backtraces and
# sanitizer reports, and 1.4-2.6x faster to compile than full -g on these
# Eigen/PCL/DDS-heavy sources (measured on mine.cpp and server main.cpp). A
# later -g level on the command line wins, so this overrides CMake's -g.
add_compile_options($<$<CONFIG:RelWithDebInfo>:-g1>)

option(SIGHTLINE_WERROR "Treat compiler warnings as errors" ON)
set(SIGHTLINE_SANITIZE "" CACHE STRING
    "Comma-separated sanitizers for every target, e.g. address,undefined")
option(SIGHTLINE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SIGHTLINE_BUILD_BENCH "Build the benchmarks" ON)
option(SIGHTLINE_WITH_SIM "Build the simulator module" ON)

find_program(SIGHTLINE_CCACHE ccache)
if(SIGHTLINE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${SIGHTLINE_CCACHE}")
  message(STATUS "sightline: using ccache at ${SIGHTLINE_CCACHE}")
endif()

# Warnings apply to our own targets only (third-party includes are SYSTEM).
add_library(sightline_warnings INTERFACE)
target_compile_options(sightline_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                    -Wnon-virtual-dtor -Wold-style-cast)
if(SIGHTLINE_WERROR)
  target_compile_options(sightline_warnings INTERFACE -Werror)
endif()

if(SIGHTLINE_SANITIZE)
  string(REPLACE "," ";" _sanitizers "${SIGHTLINE_SANITIZE}")
  foreach(_s IN LISTS _sanitizers)
    if(NOT _s MATCHES "^(address|undefined|leak|thread)$")
      message(FATAL_ERROR "SIGHTLINE_SANITIZE: unknown sanitizer '${_s}'")
    endif()
  endforeach()
  set(_flag "-fsanitize=${SIGHTLINE_SANITIZE}")
  # -O1 (after CMake's -O2, so it wins): the sanitizer build compiles 2.6x
  # faster than at -O2 -g and its reports keep exact lines; tests run ~1.3x
  # slower, far less than the compile time saved.
  add_compile_options(${_flag} -O1 -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(${_flag})
  message(STATUS "sightline: sanitizers ${SIGHTLINE_SANITIZE}")
endif()

# Real data made by others (scans, worlds) is copied into tests/data with its
# attribution, so that a clean clone tests against it.

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

# ---------------------------------------------------------------------------
# Modules, in dependency order (see docs/architecture.md).
# ---------------------------------------------------------------------------
add_subdirectory(core)
add_subdirectory(api)
add_subdirectory(io)
add_subdirectory(storage)
add_subdirectory(agent)
add_subdirectory(server)
if(SIGHTLINE_WITH_SIM)
  add_subdirectory(sim)
endif()
add_subdirectory(tools)

if(SIGHTLINE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SIGHTLINE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
