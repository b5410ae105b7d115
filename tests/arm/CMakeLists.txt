# The granular core and its physics tests alone, for a cross build (scripts/test-arm): no Simbody,
# CGAL, HDF5 or MPI, whose foreign-architecture packages the core does not need.
cmake_minimum_required(VERSION 3.25)
project(triax_granular_tests LANGUAGES C CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

set(triax_root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
add_library(triax_warnings INTERFACE)
target_compile_options(triax_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(hwy REQUIRED)
add_subdirectory(${triax_root}/granular granular)

# The packing files the fixtures read (the rest of formats/ needs toml++).
add_library(triax_packing_file STATIC ${triax_root}/formats/src/PackingFile.cpp)
target_include_directories(triax_packing_file PUBLIC ${triax_root}/formats/include)
target_link_libraries(triax_packing_file PUBLIC triax_granular PRIVATE triax_warnings)

add_library(triax_catch_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/catch_main.cpp)
file(GLOB physics_tests ${triax_root}/tests/granular/test_*.cpp)
add_executable(triax_tests_granular ${physics_tests})
target_link_libraries(triax_tests_granular PRIVATE triax_catch_main)
target_link_libraries(triax_tests_granular PRIVATE triax_granular triax_packing_file triax_warnings)
target_compile_definitions(triax_tests_granular PRIVATE TRIAX_TEST_DATA="${triax_root}/tests/data")

# The kernels' stores inside their arrays (tests/kernels), on their guarded build.
set(TRIAX_CATCH_MAIN triax_catch_main)
include(${triax_root}/tests/kernels/bounds.cmake)
