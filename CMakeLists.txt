cmake_minimum_required(VERSION 3.20)
project(pyre VERSION 0.1.0 DESCRIPTION "Physically based fire: simulate, bake, render" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(PyreDependencies)
include(PyreWarnings)
include(PyreEmbed)

# libFuzzer harnesses (clang only; scripts/sanitize.sh builds them with the sanitizers):
# every library gets libFuzzer's coverage instrumentation.
option(PYRE_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang)" OFF)
if(PYRE_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(plugin)
add_subdirectory(standalone)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(PYRE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
option(PYRE_BENCH "Build the benchmarks of bench/ (scripts/bench.sh)" ON)
if(PYRE_BENCH)
  add_subdirectory(bench)
endif()
