if(NOT TUMBLER_SUPERQUADRICS)
  message(STATUS "Tumbler: tests need the superquadric engine (-DTUMBLER_SUPERQUADRICS=ON); not built")
  return()
endif()
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(tumbler_test_main STATIC test_main.cpp)
target_link_libraries(tumbler_test_main PUBLIC tumbler_core GTest::gtest tumbler_warnings)
target_include_directories(tumbler_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# tumbler_add_test(<source> [LIBS ...]): one executable per test file; ctest lists every test
# (typed tests carry the backend and precision in their names: Suite/Serial_double.Name).
function(tumbler_add_test src)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE tumbler_test_main ${T_LIBS})
  # The tests' environment (OMP_NUM_THREADS=2, TUMBLER_SOURCE_DIR, ...) is set in processors.cmake.in.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# tests/<layer>/test_*.cpp link only the layer they test (and what it depends on).
set(layer_libs_core tumbler_core)
set(layer_libs_shapes tumbler_shapes Eigen3::Eigen)
set(layer_libs_kernels tumbler_kernels Eigen3::Eigen)
set(layer_libs_physics tumbler_kernels tumbler_analysis Eigen3::Eigen)
set(layer_libs_io tumbler_io tumbler_kernels)
set(layer_libs_analysis tumbler_analysis)
set(layer_libs_apps tumbler_driver tumbler_io tumbler_kernels)
foreach(layer core shapes kernels physics io analysis apps)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/test_*.cpp)
  foreach(src ${srcs})
    tumbler_add_test(${src} LIBS ${layer_libs_${layer}})
    if(layer STREQUAL "apps")
      # End-to-end tests drive the real program.
      get_filename_component(name ${src} NAME_WE)
      target_compile_definitions(${name} PRIVATE TUMBLER_EXE="$<TARGET_FILE:tumbler>" TUMBLER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
      add_dependencies(${name} tumbler)
    endif()
  endforeach()
endforeach()

# Mesh-wall physics reads the STL files it writes with io::load_stl.
target_link_libraries(test_mesh_wall PRIVATE tumbler_io)

# After every discovered test: OpenMP tests take both processors (see processors.cmake.in).
configure_file(processors.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/processors.cmake @ONLY)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/processors.cmake)

# The prepared GPU run (perf/gpu/run) lists its steps from a host build: a check that the script
# parses and names every phase, since CI has no GPU to run it on.
add_test(NAME GpuRun.ListsEveryPhase
  COMMAND ${CMAKE_SOURCE_DIR}/perf/gpu/run ${CMAKE_CURRENT_BINARY_DIR}/gpu-run-list --cpu --build ${CMAKE_BINARY_DIR} --list)
set_tests_properties(GpuRun.ListsEveryPhase PROPERTIES
  PASS_REGULAR_EXPRESSION "tests \\(--gtest_filter=.*demo: tumbler run.*spheres_4M float.*ellipsoids_200k double --accumulation half_scatter.*--pair-policy team --team-size 8 --vector-length 16.*kernels: bench_kernel_step")

# A run divided among ranks (tests/ranks/): one executable run by mpiexec on 1, 2, 3 and 4 ranks
# (more ranks than this machine's cores: oversubscribed, each rank on one thread).
if(TARGET MPI::MPI_CXX AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(test_mpi_run PRIVATE TUMBLER_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_executable(test_ranks ranks/test_ranks.cpp)
  target_link_libraries(test_ranks PRIVATE tumbler_kernels GTest::gtest tumbler_warnings)
  target_include_directories(test_ranks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(np 1 2 3 4)
    add_test(NAME Ranks.np${np} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:test_ranks>)
    set_tests_properties(Ranks.np${np} PROPERTIES TIMEOUT 600 PROCESSORS 2
      ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
  endforeach()
endif()
