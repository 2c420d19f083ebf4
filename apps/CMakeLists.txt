# The run driver (apps/driver/): the step/frame/checkpoint/guard/signal loop around an Engine, a
# library the tumbler program, the tests and the benchmarks share.
file(GLOB TUMBLER_DRIVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/driver/*.cpp)
add_library(tumbler_driver STATIC ${TUMBLER_DRIVER_SOURCES})
target_link_libraries(tumbler_driver PUBLIC tumbler_io tumbler_kernels fmt::fmt PRIVATE tumbler_warnings)

# The tumbler program: thin subcommands.
file(GLOB TUMBLER_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(tumbler ${TUMBLER_APP_SOURCES})
target_link_libraries(tumbler PRIVATE tumbler_driver tumbler_kernels tumbler_io tumbler_analysis CLI11::CLI11 fmt::fmt tumbler_warnings)
target_compile_definitions(tumbler PRIVATE TUMBLER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
