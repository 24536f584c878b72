find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(gridnav_core STATIC
  src/sheet.cpp
  src/torus_fft.cpp
  src/network.cpp
  src/decoder.cpp
  src/module_set.cpp
  src/phase_decoder.cpp
  src/path_integrator.cpp
  src/ekf.cpp
  src/estimator/attitude.cpp
  src/estimator/dead_reckoning_covariance.cpp
  src/estimator/dvl_queue.cpp
  src/estimator/ekf_feed.cpp
  src/estimator/estimator_params.cpp
  src/estimator/fix_gate.cpp
  src/estimator/grid_kalman_fusion.cpp
  src/estimator/grid_cell_estimate.cpp
  src/estimator/heading_buffer.cpp
  src/estimator/rts_smoother.cpp
  src/estimator/procrustes.cpp
  src/estimator/streaming_estimator.cpp
  src/estimator/velocity_integrator.cpp
  src/estimator/vertical_channel.cpp
  src/simd/dispatch.cpp
  src/simd/kernels_generic.cpp)
add_library(gridnav::core ALIAS gridnav_core)
# The SIMD kernels again, for AVX2 + FMA, chosen at run time when the CPU has them.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(gridnav_core PRIVATE src/simd/kernels_avx2.cpp)
  set_source_files_properties(src/simd/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
  target_compile_definitions(gridnav_core PRIVATE GRIDNAV_HAVE_AVX2=1)
endif()
target_include_directories(gridnav_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(gridnav_core PUBLIC Eigen3::Eigen)
set_target_properties(gridnav_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(gridnav_core PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
if(GRIDNAV_NATIVE)
  target_compile_options(gridnav_core PRIVATE -march=native)
endif()

if(GRIDNAV_BUILD_TESTS)
  find_package(GTest REQUIRED)
  add_executable(gridnav_tests
    tests/test_sheet.cpp
    tests/test_torus_fft.cpp
    tests/test_network.cpp
    tests/test_integrator.cpp
    tests/test_ekf.cpp
    tests/test_estimator.cpp
    tests/test_ekf_structured.cpp
    tests/test_fixes.cpp
    tests/test_modules.cpp
    tests/test_rts_smoother.cpp)
  target_link_libraries(gridnav_tests PRIVATE gridnav::core GTest::gtest GTest::gtest_main)
  include(GoogleTest)
  gtest_discover_tests(gridnav_tests DISCOVERY_TIMEOUT 60)
endif()
