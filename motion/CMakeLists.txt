# umf::motion: skeleton, Motion/Scene types, file formats (npy, npz, BVH, JSON), features, importers.
file(GLOB UMF_MOTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(umf_motion STATIC ${UMF_MOTION_SOURCES})
add_library(umf::motion ALIAS umf_motion)
target_include_directories(umf_motion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(umf_motion PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)
