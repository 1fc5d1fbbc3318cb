# The example controller (issue 7): umf_pd_tracker, PD tracking of streamed frames on the people's
# own MuJoCo humanoids, and umf_pd_controller, the program that subscribes to `umf serve` and
# runs it (README.md here).
add_library(umf_pd_tracker STATIC pd_tracker.cpp)
add_library(umf::pd_tracker ALIAS umf_pd_tracker)
target_include_directories(umf_pd_tracker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(umf_pd_tracker PUBLIC umf::bridge umf::sim umf::retarget mujoco::mujoco)

add_executable(umf_pd_controller main.cpp)
target_link_libraries(umf_pd_controller PRIVATE umf_pd_tracker CLI11::CLI11)
# Defaults found in the source tree the binary was built from (overridable on the command line).
target_compile_definitions(umf_pd_controller PRIVATE
  UMF_EXAMPLE_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes"
  UMF_EXAMPLE_MODELS_DIR="${CMAKE_SOURCE_DIR}/models")
# Beside build/umf, so that the README's commands stay short.
set_target_properties(umf_pd_controller PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
