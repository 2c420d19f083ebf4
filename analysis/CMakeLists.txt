file(GLOB TUMBLER_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(TUMBLER_ANALYSIS_SOURCES)
  add_library(tumbler_analysis STATIC ${TUMBLER_ANALYSIS_SOURCES})
  target_link_libraries(tumbler_analysis PUBLIC tumbler_io Eigen3::Eigen PRIVATE tumbler_warnings)
else()
  add_library(tumbler_analysis INTERFACE)
  target_link_libraries(tumbler_analysis INTERFACE tumbler_io Eigen3::Eigen)
endif()

# toml++ does not compile through nvcc (cudafe++ breaks its generic lambdas). These files use no Kokkos,
# so with a CUDA Kokkos, nvcc_wrapper hands them to the host compiler alone. analyze_reports.cpp and
# compare_reports.cpp hold code split off analyze.cpp and compare_runs.cpp and stay host-only with them.
if(Kokkos_CXX_COMPILER_ID STREQUAL "NVIDIA")
  set_source_files_properties(analyze.cpp analyze_reports.cpp compare_runs.cpp compare_reports.cpp frame_measures.cpp
                              PROPERTIES COMPILE_OPTIONS --host-only)
endif()
