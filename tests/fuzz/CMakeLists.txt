# Fuzz targets for the input readers: a project of its own, configured by scripts/fuzz with
# clang (libFuzzer + ASan + UBSan). The main build never includes this directory.
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14 -DKokkos_ROOT=...
cmake_minimum_required(VERSION 3.25)
project(TumblerFuzz LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}")
endif()

get_filename_component(TUMBLER_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

# The readers' dependencies only: core headers need Kokkos (the checkpoint fills Kokkos views).
find_package(Kokkos 3.4 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(fmt REQUIRED)

set(TUMBLER_FUZZ_SANITIZE address,undefined)
set(san_compile -fsanitize=fuzzer-no-link,${TUMBLER_FUZZ_SANITIZE} -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g -O1)
set(san_link -fsanitize=fuzzer,${TUMBLER_FUZZ_SANITIZE} -fno-sanitize-recover=undefined)

# The io readers (only these sources: the writers and kernels are not fuzzed).
# The scene reader is its TOML layer, its table readers and its checks, and reads [initial_state]
# files and STL meshes.
add_library(tumbler_fuzz_io STATIC
  ${TUMBLER_ROOT}/io/scene_reader.cpp
  ${TUMBLER_ROOT}/io/toml_section.cpp
  ${TUMBLER_ROOT}/io/scene_tables_model.cpp
  ${TUMBLER_ROOT}/io/scene_tables_geometry.cpp
  ${TUMBLER_ROOT}/io/scene_checks.cpp
  ${TUMBLER_ROOT}/io/initial_state.cpp
  ${TUMBLER_ROOT}/io/placed_mesh.cpp
  ${TUMBLER_ROOT}/io/stl_mesh.cpp
  ${TUMBLER_ROOT}/io/trajectory_reader.cpp
  ${TUMBLER_ROOT}/io/checkpoint.cpp)
target_include_directories(tumbler_fuzz_io PUBLIC ${TUMBLER_ROOT})
target_compile_options(tumbler_fuzz_io PUBLIC ${san_compile} -Wall -Wextra)
target_link_libraries(tumbler_fuzz_io PUBLIC Kokkos::kokkos HDF5::HDF5 PkgConfig::TOMLPP fmt::fmt)

foreach(t scene trajectory checkpoint)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE tumbler_fuzz_io)
  target_link_options(fuzz_${t} PRIVATE ${san_link})
  target_compile_definitions(fuzz_${t} PRIVATE TUMBLER_FUZZ_SEEDS="${CMAKE_CURRENT_SOURCE_DIR}/seeds")
endforeach()
