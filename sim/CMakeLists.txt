# umf::sim: N humanoids in one MuJoCo scene (scene builder, headless rendering; later playback
# and plausibility).
file(GLOB UMF_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(umf_sim STATIC ${UMF_SIM_SOURCES})
add_library(umf::sim ALIAS umf_sim)
target_include_directories(umf_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                   PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(umf_sim PUBLIC umf::retarget mujoco::mujoco Eigen3::Eigen)
# Rendering (render.cpp): an OpenGL context from EGL (libglvnd's libEGL, Mesa's surfaceless
# platform). Debian's MuJoCo 2.2.2 loads its GL functions from whichever of libEGL / libGL is
# already loaded in the process, so linking libEGL is all it needs. zlib: the PNG encoder.
find_package(OpenGL REQUIRED COMPONENTS EGL)
target_link_libraries(umf_sim PRIVATE OpenGL::EGL ZLIB::ZLIB)
