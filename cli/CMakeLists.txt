# The `umf` binary: a thin layer over the module libraries.
file(GLOB UMF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(umf ${UMF_CLI_SOURCES})
target_link_libraries(umf PRIVATE umf::motion umf::generator umf::bench umf::retarget umf::sim umf::bridge
                              CLI11::CLI11)
target_compile_definitions(umf PRIVATE UMF_VERSION="${PROJECT_VERSION}")
# The binary lands at build/umf so that the README's commands stay short.
set_target_properties(umf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
