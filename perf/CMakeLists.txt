# Benchmarks: scene-level throughput (bench_drum) and Google Benchmark kernel benchmarks.
add_executable(bench_drum bench_drum.cpp)
target_link_libraries(bench_drum PRIVATE tumbler_kernels tumbler_io tumbler_warnings)
# Memory by View label at its peak, a Kokkos Tools library for any Tumbler program (its header).
add_library(tumbler_memory_by_label SHARED memory_by_label.cpp)
target_link_libraries(tumbler_memory_by_label PRIVATE tumbler_warnings)

# The speed/accuracy study (docs/performance.md): cost and error of every numerics knob.
if(TUMBLER_SUPERQUADRICS)
  add_executable(bench_tradeoff bench_tradeoff.cpp)
  target_link_libraries(bench_tradeoff PRIVATE tumbler_kernels tumbler_io tumbler_warnings)
  target_compile_definitions(bench_tradeoff PRIVATE TUMBLER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # One superquadric solve alone: cost (time, or callgrind instruction counts) and accuracy per shortcut.
  add_executable(bench_sq_solve bench_sq_solve.cpp)
  target_link_libraries(bench_sq_solve PRIVATE tumbler_kernels tumbler_warnings)
  # The ellipsoid solve over SIMD lanes (W pairs at a time) against one pair at a time.
  add_executable(bench_ellipsoid_lanes bench_ellipsoid_lanes.cpp)
  target_link_libraries(bench_ellipsoid_lanes PRIVATE tumbler_kernels tumbler_warnings)
  if(OpenMP_CXX_FOUND)
    target_compile_options(bench_ellipsoid_lanes PRIVATE -fopenmp-simd)
  endif()
  # The error of superquadric contact reuse against solving every step, on a settled bed.
  add_executable(bench_contact_reuse bench_contact_reuse.cpp)
  target_link_libraries(bench_contact_reuse PRIVATE tumbler_kernels tumbler_io tumbler_warnings)
endif()

find_package(benchmark QUIET)
file(GLOB TUMBLER_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_kernel_*.cpp)
if(benchmark_FOUND)
  foreach(src ${TUMBLER_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE tumbler_kernels tumbler_io benchmark::benchmark tumbler_warnings)
    target_compile_definitions(${name} PRIVATE TUMBLER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endforeach()
endif()
