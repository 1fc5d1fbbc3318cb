cmake_minimum_required(VERSION 3.25)
project(umf VERSION 0.1.0 LANGUAGES CXX C)

# Release by default: the generator trains on CPU and every benchmark assumes optimised code.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(UMF_WERROR "Treat warnings as errors" OFF)
# The engine trains on CPU: Eigen's GEMM is about 3x faster with AVX2/FMA than with the SSE2
# baseline, and on this project's VM (AMD Zen 5, full-width AVX-512) AVX-512 doubles it again
# (one core, 2176 x 512 x 1024: 118 against 57 GFLOP/s). Builds are made on the machine that
# runs them (scripts/build), so native is safe; turn it off to build a binary for other CPUs.
option(UMF_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
if(UMF_NATIVE)
  add_compile_options(-march=native)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12's AVX-512 intrinsics warn falsely (see the header): silenced in that header only
    add_compile_options(
      "$<$<COMPILE_LANGUAGE:CXX>:SHELL:-include ${CMAKE_SOURCE_DIR}/cmake/intrinsics_gcc12.h>")
  endif()
endif()
add_compile_options(-Wall -Wextra)
if(UMF_WERROR)
  add_compile_options(-Werror)
endif()

# Shared test data lives beside the repository (../shared/data); tests skip with a message when it is absent.
set(UMF_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder holding shared docs/ and data/")
get_filename_component(UMF_SHARED_DIR "${UMF_SHARED_DIR}" ABSOLUTE)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)
find_package(cppzmq REQUIRED)  # Debian's cppzmq-dev (libzmq3-dev through pkg-config): target cppzmq
find_package(mujoco REQUIRED)  # Debian's libmujoco-dev 2.2.2: target mujoco::mujoco

add_subdirectory(motion)
add_subdirectory(generator)
add_subdirectory(bench)
add_subdirectory(retarget)
add_subdirectory(sim)
add_subdirectory(bridge)
add_subdirectory(cli)
add_subdirectory(examples)  # programs that use the libraries as an outside user would

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
