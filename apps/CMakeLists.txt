file(GLOB TUMBLER_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(tumbler ${TUMBLER_APP_SOURCES})
target_link_libraries(tumbler PRIVATE tumbler_kernels tumbler_io tumbler_analysis CLI11::CLI11 fmt::fmt tumbler_warnings)
target_compile_definitions(tumbler PRIVATE TUMBLER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
