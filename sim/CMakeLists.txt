# umf::sim: N humanoids in one MuJoCo scene (scene builder; later playback and plausibility).
file(GLOB UMF_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(umf_sim STATIC ${UMF_SIM_SOURCES})
add_library(umf::sim ALIAS umf_sim)
target_include_directories(umf_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                   PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(umf_sim PUBLIC umf::retarget mujoco::mujoco Eigen3::Eigen)
