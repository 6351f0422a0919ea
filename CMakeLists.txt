cmake_minimum_required(VERSION 3.16)
project(cocarry VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COCARRY_WERROR "Treat warnings in project code as errors" ON)
option(COCARRY_BUILD_BENCHMARKS "Build Google Benchmark targets" ON)
option(COCARRY_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(Bullet REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(Java COMPONENTS Development)

# Warning flags for project code only (generated LCM headers are included as SYSTEM).
add_library(cocarry_warnings INTERFACE)
target_compile_options(cocarry_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false -Wmaybe-uninitialized inside Eigen's fixed-size decompositions (known GCC/Eigen issue).
  target_compile_options(cocarry_warnings INTERFACE -Wno-maybe-uninitialized)
endif()
if(COCARRY_WERROR)
  target_compile_options(cocarry_warnings INTERFACE -Werror)
endif()

# Where the one robot model lives; every binary gets it as its default --urdf.
set(COCARRY_URDF "${CMAKE_SOURCE_DIR}/common/urdf/cocarry_wmm.urdf")
set(COCARRY_CONFIG_DIR "${CMAKE_SOURCE_DIR}/config")

include(${CMAKE_SOURCE_DIR}/cmake/CocarryHelpers.cmake)

enable_testing()

add_subdirectory(lcmtypes)
add_subdirectory(common)
add_subdirectory(sim)
add_subdirectory(processes)
add_subdirectory(tools)
add_subdirectory(tests)
if(COCARRY_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(COCARRY_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
