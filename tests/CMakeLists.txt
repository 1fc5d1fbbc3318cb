include(GoogleTest)

# One test binary per module: tests/<module>/*_test.cpp.
function(umf_add_module_tests module)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(umf_${module}_tests ${sources} ${CMAKE_CURRENT_SOURCE_DIR}/common/test_paths.cpp
                                     ${CMAKE_CURRENT_SOURCE_DIR}/common/python.cpp
                                     ${CMAKE_CURRENT_SOURCE_DIR}/common/fixtures.cpp
                                     ${CMAKE_CURRENT_SOURCE_DIR}/common/cli_run.cpp
                                     ${CMAKE_CURRENT_SOURCE_DIR}/common/child_process.cpp)
  target_include_directories(umf_${module}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
  target_link_libraries(umf_${module}_tests PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(umf_${module}_tests PRIVATE
    UMF_SHARED_DIR="${UMF_SHARED_DIR}"
    UMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    UMF_CLI_PATH="$<TARGET_FILE:umf>")
  if(module STREQUAL "cli")
    add_dependencies(umf_${module}_tests umf)  # these tests run the built binary
  endif()
  # CTest runs tests side by side on the two cores: one OpenMP thread each, no spinning.
  gtest_discover_tests(umf_${module}_tests DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=PASSIVE")
endfunction()

umf_add_module_tests(motion umf::motion)
if(TARGET umf_generator)
  umf_add_module_tests(generator umf::generator)
endif()
if(TARGET umf_retarget)
  if(TARGET umf_generator)  # the IK tests retarget procedural corpus clips too
    umf_add_module_tests(retarget umf::retarget umf::generator)
    target_compile_definitions(umf_retarget_tests PRIVATE UMF_TEST_HAVE_GENERATOR=1)
  else()
    umf_add_module_tests(retarget umf::retarget)
  endif()
endif()
if(TARGET umf_sim)
  umf_add_module_tests(sim umf::sim umf::retarget umf::generator)
endif()
umf_add_module_tests(cli umf::motion umf::generator)
if(TARGET umf_bridge)
  umf_add_module_tests(bridge umf::bridge)
  add_dependencies(umf_bridge_tests umf)  # the cross-process tests run `umf serve`
  if(TARGET umf_pd_controller)  # and the example controller against it
    add_dependencies(umf_bridge_tests umf_pd_controller)
    target_compile_definitions(umf_bridge_tests PRIVATE
      UMF_PD_CONTROLLER_PATH="$<TARGET_FILE:umf_pd_controller>")
  endif()
endif()
if(TARGET umf_pd_tracker)  # the example controller's tracker (examples/pd_controller)
  umf_add_module_tests(examples umf_pd_tracker umf::sim umf::retarget umf::bridge)
endif()
