cmake_minimum_required(VERSION 3.25)
project(triax VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the DEM loops are useless unoptimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TRIAX_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
add_library(triax_warnings INTERFACE)
target_compile_options(triax_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion $<$<BOOL:${TRIAX_WERROR}>:-Werror>)

# CTest must come before any CGAL lookup (CGAL's config turns BUILD_TESTING off).
include(CTest)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(MPI REQUIRED COMPONENTS C)
find_package(hwy REQUIRED)  # Highway: the vector loops, one source for every instruction set

add_subdirectory(granular)
add_subdirectory(formats)
add_subdirectory(parallel)
add_subdirectory(rigid)
add_subdirectory(coupling)
add_subdirectory(analysis)
add_subdirectory(scenarios)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
