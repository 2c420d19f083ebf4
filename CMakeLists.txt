cmake_minimum_required(VERSION 3.25)
project(Tumbler VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TUMBLER_BUILD_TESTS "Build the test suite" ON)
option(TUMBLER_BUILD_PERF "Build the benchmarks" ON)

find_package(Kokkos 3.4 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP)

message(STATUS "Kokkos ${Kokkos_VERSION} from ${Kokkos_DIR}; devices: ${Kokkos_DEVICES}")

# Warnings for the project's own code only.
add_library(tumbler_warnings INTERFACE)
target_compile_options(tumbler_warnings INTERFACE
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-Wall -Wextra>)

configure_file(core/version.hpp.in ${CMAKE_BINARY_DIR}/generated/core/version.hpp @ONLY)

# Layers, dependencies one way: apps -> analysis/io -> kernels -> shapes -> core.
add_library(tumbler_core INTERFACE)
target_include_directories(tumbler_core INTERFACE ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(tumbler_core INTERFACE Kokkos::kokkos)

add_library(tumbler_shapes INTERFACE)
target_link_libraries(tumbler_shapes INTERFACE tumbler_core)

add_subdirectory(kernels)
add_subdirectory(io)
add_subdirectory(analysis)
add_subdirectory(apps)

if(TUMBLER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TUMBLER_BUILD_PERF)
  add_subdirectory(perf)
endif()
