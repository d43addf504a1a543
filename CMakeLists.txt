cmake_minimum_required(VERSION 3.20)
# C is needed by Cyclone DDS's idlc_generate (server/DDS layer).
project(rtfgo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# compile_commands.json for clang-tidy (.ci/format-check).
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Executables land in the build root (build/rtfgo-replay, ...).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

option(RTFGO_WERROR "Treat warnings as errors" OFF)
option(RTFGO_BUILD_TESTS "Build the tests" ON)
option(RTFGO_BUILD_BENCH "Build the benchmarks" ON)

set(RTFGO_SANITIZE "" CACHE STRING
  "Sanitizers for rtfgo's own targets, a list passed to -fsanitize= (e.g. address;undefined or thread)")
option(RTFGO_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)

# Warnings for our own targets only (not for third-party headers).
add_library(rtfgo_warnings INTERFACE)
target_compile_options(rtfgo_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(RTFGO_WERROR)
  target_compile_options(rtfgo_warnings INTERFACE -Werror)
endif()

# Sanitizer and fuzzing instrumentation, carried by rtfgo_warnings because every
# rtfgo target (library, executable, test) links it; third-party libraries stay
# uninstrumented. Any finding aborts (no recovery), so a test that trips a
# sanitizer fails.
add_library(rtfgo_sanitize INTERFACE)
if(RTFGO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RTFGO_FUZZ=ON needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  list(APPEND RTFGO_SANITIZE address undefined)
  list(REMOVE_DUPLICATES RTFGO_SANITIZE)
  # Coverage for the code under test; the fuzz executables add -fsanitize=fuzzer (libFuzzer's main).
  target_compile_options(rtfgo_sanitize INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(RTFGO_SANITIZE)
  list(JOIN RTFGO_SANITIZE "," rtfgo_sanitizers)
  target_compile_options(rtfgo_sanitize INTERFACE
    -fsanitize=${rtfgo_sanitizers} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(rtfgo_sanitize INTERFACE -fsanitize=${rtfgo_sanitizers})
endif()
target_link_libraries(rtfgo_warnings INTERFACE rtfgo_sanitize)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)

# Core: the estimator (Eigen, Ceres, GeographicLib; no transport, JSON or DDS).
add_subdirectory(estimator)
# GNSS measurement preparation from raw observations (RINEX, ephemeris, SPP).
add_subdirectory(gnss)
# File formats and config parsing (JSON lives here, not in the core).
add_subdirectory(io)
# Accuracy metrics (availability, RMSE, A(theta)).
add_subdirectory(eval)
# Simulator with known truth (tests, benchmarks, rtfgo-load).
add_subdirectory(sim)
# Command-line tools over the core (rtfgo-replay, rtfgo-experiments, plots).
add_subdirectory(tools)
# The DDS wire layer shared by the server, the client library and the tools.
add_subdirectory(proto)
add_subdirectory(server)
# The load tester: spawns the server in-process, simulated or dataset vehicles.
add_subdirectory(tools/load)
add_subdirectory(client)

if(RTFGO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RTFGO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(RTFGO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# cmake --install (server, tools, configs, systemd unit) and the Debian packages.
include(cmake/install.cmake)
