# umf::bench: the benchmarks that `umf bench NAME` runs (each prints a JSON object last).
file(GLOB UMF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(umf_bench STATIC ${UMF_BENCH_SOURCES})
add_library(umf::bench ALIAS umf_bench)
target_include_directories(umf_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(umf_bench PUBLIC umf::motion umf::generator umf::retarget umf::sim
                                       umf::bridge nlohmann_json::nlohmann_json)
# retarget_bench.cpp reads the humanoid templates of this checkout (or $UMF_MODELS_DIR)
target_compile_definitions(umf_bench PRIVATE UMF_BENCH_MODELS_DIR="${CMAKE_SOURCE_DIR}/models")
