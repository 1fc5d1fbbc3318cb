# umf::retarget: MuJoCo humanoids for umf skeletons (MJCF writer, hinge table) and, later, the
# joint-position to joint-angle solver.
file(GLOB UMF_RETARGET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(umf_retarget STATIC ${UMF_RETARGET_SOURCES})
add_library(umf::retarget ALIAS umf_retarget)
target_include_directories(umf_retarget PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(umf_retarget PUBLIC umf::motion mujoco::mujoco Eigen3::Eigen
                                   PRIVATE nlohmann_json::nlohmann_json)
