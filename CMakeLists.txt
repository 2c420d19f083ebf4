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

# Kokkos after 4.6.01 builds View on mdspan; with g++ 12 and [[no_unique_address]] an assignment
# to a default-constructed View crashes (docs/kokkos.md). Probe host-only Kokkos builds of that
# era once at configure time and stop with the remedy rather than build programs that crash.
if(Kokkos_VERSION VERSION_GREATER 4.6.1 AND NOT CMAKE_CROSSCOMPILING
   AND NOT Kokkos_DEVICES MATCHES "CUDA|HIP|SYCL|OPENMPTARGET|OPENACC"
   AND NOT TUMBLER_VIEW_PROBE_PASSED STREQUAL "${Kokkos_DIR};${CMAKE_CXX_FLAGS}")
  unset(TUMBLER_VIEW_PROBE_RUN CACHE)
  unset(TUMBLER_VIEW_PROBE_COMPILE CACHE)
  try_run(TUMBLER_VIEW_PROBE_RUN TUMBLER_VIEW_PROBE_COMPILE
    ${CMAKE_BINARY_DIR}/kokkos_view_probe ${CMAKE_SOURCE_DIR}/core/kokkos_view_probe.cpp
    LINK_LIBRARIES Kokkos::kokkos
    CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
    COMPILE_OUTPUT_VARIABLE TUMBLER_VIEW_PROBE_LOG
    RUN_OUTPUT_VARIABLE TUMBLER_VIEW_PROBE_OUT)
  if(NOT TUMBLER_VIEW_PROBE_COMPILE)
    message(FATAL_ERROR "core/kokkos_view_probe.cpp does not compile against Kokkos ${Kokkos_VERSION} "
      "(${Kokkos_DIR}):\n${TUMBLER_VIEW_PROBE_LOG}")
  elseif(NOT TUMBLER_VIEW_PROBE_RUN EQUAL 0)
    message(FATAL_ERROR "Kokkos ${Kokkos_VERSION} (${Kokkos_DIR}) crashes when a View is assigned "
      "to a default-constructed View (core/kokkos_view_probe.cpp: ${TUMBLER_VIEW_PROBE_RUN}, "
      "where 0 is success), so every tumbler run would crash. This is the mdspan-based "
      "View compiled by ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} with "
      "[[no_unique_address]]. Rebuild Kokkos with -DKokkos_ENABLE_IMPL_VIEW_LEGACY=ON, or build "
      "both Kokkos and Tumbler with -DCMAKE_CXX_FLAGS=-DMDSPAN_IMPL_USE_ATTRIBUTE_NO_UNIQUE_ADDRESS=0 "
      "(docs/kokkos.md).")
  endif()
  message(STATUS "Kokkos View probe: assignment to a default-constructed View works")
  set(TUMBLER_VIEW_PROBE_PASSED "${Kokkos_DIR};${CMAKE_CXX_FLAGS}" CACHE INTERNAL "")
endif()

# Warnings for the project's own code only.
add_library(tumbler_warnings INTERFACE)
target_compile_options(tumbler_warnings INTERFACE
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-Wall -Wextra>)

# The host's own instruction set by default (on this project's machines AVX2, FMA and AVX-512; measured
# +13% on the 5k-ellipsoid drum, docs/performance.md), as a build from source for the machine it
# runs on; "generic" for a binary that must run on any CPU of the architecture. Builds for a
# device (CUDA, HIP, SYCL) stay generic on the host: they are made to run on another machine.
# Host builds never contract a*b+c into a fused multiply-add behind the code's back: the same
# expression then rounds the same way wherever it is inlined, so the kernels that promise the
# same bits on Serial (a team row against a range row, a split run against a whole one) keep
# that promise on every instruction set (and contraction measured no faster here).
set(TUMBLER_ARCH "native" CACHE STRING "Host instruction set: native (-march=native) or generic")
set_property(CACHE TUMBLER_ARCH PROPERTY STRINGS native generic)
if(NOT TUMBLER_ARCH MATCHES "^(native|generic)$")
  message(FATAL_ERROR "TUMBLER_ARCH is '${TUMBLER_ARCH}': use native (-march=native, the default) or generic")
endif()
set(TUMBLER_HOST_FLAGS "")
if(TUMBLER_ARCH STREQUAL "native" AND NOT CMAKE_CROSSCOMPILING AND NOT Kokkos_DEVICES MATCHES "CUDA|HIP|SYCL|OPENMPTARGET|OPENACC")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native TUMBLER_HAS_MARCH_NATIVE)
  if(TUMBLER_HAS_MARCH_NATIVE)
    set(TUMBLER_HOST_FLAGS "-march=native")
  else()
    message(STATUS "TUMBLER_ARCH=native: the compiler takes no -march=native; building generic")
  endif()
endif()
if(TUMBLER_HOST_FLAGS)
  set(TUMBLER_ARCH_DESCRIPTION "native (${TUMBLER_HOST_FLAGS})")
else()
  set(TUMBLER_ARCH_DESCRIPTION "generic")
endif()
# Nor do they set errno from the math library (no kernel reads it): a square root is then one
# instruction, without a test and a library call behind it, and loops holding one can vectorise.
if(NOT Kokkos_DEVICES MATCHES "CUDA|HIP|SYCL|OPENMPTARGET|OPENACC" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  list(APPEND TUMBLER_HOST_FLAGS -ffp-contract=off -fno-math-errno)
endif()
message(STATUS "Host instruction set: ${TUMBLER_ARCH_DESCRIPTION}")

configure_file(core/version.hpp.in ${CMAKE_BINARY_DIR}/generated/core/version.hpp @ONLY)

# Layers, dependencies one way: apps -> analysis/io -> kernels -> shapes -> core.
add_library(tumbler_core INTERFACE)
target_include_directories(tumbler_core INTERFACE ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(tumbler_core INTERFACE Kokkos::kokkos)
if(TUMBLER_HOST_FLAGS)
  target_compile_options(tumbler_core INTERFACE $<$<COMPILE_LANGUAGE:CXX>:${TUMBLER_HOST_FLAGS}>)
endif()

# The ranks of a run (core/comm.hpp): MPI when found (-DTUMBLER_MPI=OFF builds without it; a run
# then has one rank).
option(TUMBLER_MPI "use MPI when it is found" ON)
add_library(tumbler_comm STATIC core/comm.cpp)
target_link_libraries(tumbler_comm PUBLIC tumbler_core PRIVATE tumbler_warnings)
set(TUMBLER_MPI_DESCRIPTION "none")
if(TUMBLER_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    target_link_libraries(tumbler_comm PRIVATE MPI::MPI_CXX)
    target_compile_definitions(tumbler_comm PRIVATE TUMBLER_HAVE_MPI)
    set(TUMBLER_MPI_DESCRIPTION "MPI ${MPI_CXX_VERSION}")
  else()
    message(STATUS "MPI not found: runs have one rank (scripts/setup installs Open MPI)")
  endif()
endif()
message(STATUS "MPI: ${TUMBLER_MPI_DESCRIPTION}")

add_library(tumbler_shapes INTERFACE)
target_link_libraries(tumbler_shapes INTERFACE tumbler_core tumbler_comm)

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
