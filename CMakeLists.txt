cmake_minimum_required(VERSION 3.18)

if(DEFINED SKBUILD_PROJECT_NAME)
  project(${SKBUILD_PROJECT_NAME} VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES CXX)
else()
  project(gridnav VERSION 0.1.0 LANGUAGES CXX)
endif()

option(GRIDNAV_BUILD_TESTS "Build the GoogleTest suite (run with ctest)" ON)
option(GRIDNAV_BUILD_PYTHON "Build the pybind11 module gridnav._core" OFF)
option(GRIDNAV_BUILD_BENCH "Build bench/gridnav_bench_pieces (C++ timing of the parts of a step)" OFF)
option(GRIDNAV_NATIVE "Compile for the build machine's CPU (-march=native); off for portable wheels" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(GRIDNAV_BUILD_TESTS)
  enable_testing()
endif()
add_subdirectory(cpp)
if(GRIDNAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(GRIDNAV_BUILD_PYTHON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core
    bindings/module.cpp
    bindings/network.cpp
    bindings/integrator.cpp
    bindings/ekf.cpp
    bindings/simd.cpp
    bindings/estimator.cpp
    bindings/modules.cpp
    bindings/smoother.cpp)
  target_link_libraries(_core PRIVATE gridnav::core)
  target_compile_definitions(_core PRIVATE GRIDNAV_VERSION="${PROJECT_VERSION}")
  # The bindings format numbers in messages with the core's formatter (cpp/src/format.hpp).
  target_include_directories(_core PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
  install(TARGETS _core LIBRARY DESTINATION gridnav)
endif()
