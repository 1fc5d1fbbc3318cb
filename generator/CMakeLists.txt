# umf::generator: the UMF engine (generator/src/nn: ops with forward/backward, blocks, optimiser,
# safetensors), the text encoder and, later, the VAE and flows. Never includes MuJoCo.
file(GLOB_RECURSE UMF_GENERATOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT UMF_GENERATOR_SOURCES)
  return()  # nothing built yet
endif()
add_library(umf_generator STATIC ${UMF_GENERATOR_SOURCES})
add_library(umf::generator ALIAS umf_generator)
target_include_directories(umf_generator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(umf_generator PUBLIC umf::motion Eigen3::Eigen nlohmann_json::nlohmann_json
                                            OpenMP::OpenMP_CXX PRIVATE ZLIB::ZLIB)
