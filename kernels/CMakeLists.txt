# Data-parallel steps, a folder per concept (docs/architecture.md): physics, geometry, search,
# forces, engine. engine/backends/*.cpp hold the explicit instantiations (one per backend and
# precision, so they compile in parallel).
file(GLOB_RECURSE TUMBLER_KERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(TUMBLER_KERNEL_SOURCES)
  add_library(tumbler_kernels STATIC ${TUMBLER_KERNEL_SOURCES})
  target_link_libraries(tumbler_kernels PUBLIC tumbler_shapes PRIVATE tumbler_warnings)
else()
  add_library(tumbler_kernels INTERFACE)
  target_link_libraries(tumbler_kernels INTERFACE tumbler_shapes)
endif()

# -DTUMBLER_SUPERQUADRICS=OFF compiles the sphere engine alone (a sphere scene runs the same
# code either way; perf/run compares the two builds to show it).
option(TUMBLER_SUPERQUADRICS "compile the superquadric engine" ON)
if(NOT TUMBLER_SUPERQUADRICS)
  target_compile_definitions(tumbler_kernels PUBLIC TUMBLER_SPHERES_ONLY)
endif()
