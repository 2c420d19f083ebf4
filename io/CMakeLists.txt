file(GLOB TUMBLER_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(TUMBLER_IO_SOURCES)
  add_library(tumbler_io STATIC ${TUMBLER_IO_SOURCES})
  target_link_libraries(tumbler_io PUBLIC tumbler_kernels HDF5::HDF5 PkgConfig::TOMLPP fmt::fmt PRIVATE tumbler_warnings)
else()
  add_library(tumbler_io INTERFACE)
  target_link_libraries(tumbler_io INTERFACE tumbler_kernels HDF5::HDF5 PkgConfig::TOMLPP fmt::fmt)
endif()

# toml++ does not compile through nvcc (cudafe++ breaks its generic lambdas). The scene reader's files (every
# .cpp that includes toml++, directly or through io/detail/toml_section.hpp) use no Kokkos, so with a CUDA
# Kokkos, nvcc_wrapper hands them to the host compiler alone.
if(Kokkos_CXX_COMPILER_ID STREQUAL "NVIDIA")
  set_source_files_properties(scene_reader.cpp toml_section.cpp scene_tables_model.cpp scene_tables_geometry.cpp
                              scene_checks.cpp ensemble.cpp PROPERTIES COMPILE_OPTIONS --host-only)
endif()
