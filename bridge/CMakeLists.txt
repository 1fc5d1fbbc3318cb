# umf::bridge: the versioned wire protocol of the ZeroMQ bridge (docs/PROTOCOL.md): topics, the
# binary frame messages, the JSON scene / end / status messages, control requests and replies,
# a recorder that rebuilds a scene from received frames, playback pacing, CurveZMQ key files.
file(GLOB UMF_BRIDGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(umf_bridge STATIC ${UMF_BRIDGE_SOURCES})
add_library(umf::bridge ALIAS umf_bridge)
target_include_directories(umf_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(umf_bridge PUBLIC umf::motion nlohmann_json::nlohmann_json cppzmq)
