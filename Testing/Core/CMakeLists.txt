include(GoogleTest)

# Core unit tests: each asserts against an independent answer (closed form, brute force
# or a naive reference), never against a recorded output of the code under test.
add_executable(pbvrCoreTests
  BricksTest.cpp
  CellWalkTest.cpp
  CpuCodeTest.cpp
  ExtremesTest.cpp
  FuzzTest.cpp
  NormalsTest.cpp
  PredictionTest.cpp
  RayTest.cpp
  RefreshTest.cpp
  RefinementTest.cpp
  RendererTest.cpp
  ShadingTest.cpp
  SoakTest.cpp
  TraversalTest.cpp
  VolumeTest.cpp)
target_link_libraries(pbvrCoreTests PRIVATE pbvr::cpu GTest::gtest GTest::gtest_main)
target_include_directories(pbvrCoreTests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(pbvrCoreTests TEST_PREFIX "core." DISCOVERY_TIMEOUT 60)

# The x86-64-v3 copy's vector code (sampling, gradients, cell ranges, the neighbours'
# choice) against the scalar code (SampleLanesTest.cpp), in an executable of its own: its
# two files must share no inline function (SampleLanesV3.cpp).
if(PBVR_HAVE_CPU_V3)
  add_executable(pbvrSampleLanesTests SampleLanesTest.cpp SampleLanesV3.cpp)
  set_source_files_properties(SampleLanesV3.cpp PROPERTIES COMPILE_OPTIONS "-march=x86-64-v3")
  target_link_libraries(pbvrSampleLanesTests PRIVATE pbvr::core GTest::gtest GTest::gtest_main)
  gtest_discover_tests(pbvrSampleLanesTests TEST_PREFIX "core." DISCOVERY_TIMEOUT 60)
  # Built with the core tests, so that ./pbvr test --sanitize, which builds those, runs it.
  add_dependencies(pbvrCoreTests pbvrSampleLanesTests)
endif()

# The CUDA backend against the CPU backend (CudaRendererTest.cpp). Plain C++: it links
# pbvr::cuda, the renderer or its "not built" stub. Without a device every rendering test
# is skipped with the reason (gtest_discover_tests marks "[  SKIPPED ]" as ctest's
# Skipped); Testing/Device/run.sh runs it on a GPU with PBVR_REQUIRE_CUDA=1.
find_package(ZLIB REQUIRED)
add_executable(pbvrCudaTests CudaRendererTest.cpp)
target_link_libraries(pbvrCudaTests PRIVATE pbvr::cuda GTest::gtest GTest::gtest_main ZLIB::ZLIB)
target_include_directories(pbvrCudaTests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../Device)
target_compile_definitions(pbvrCudaTests PRIVATE PBVR_DATA_DIR="${PBVR_DATA_DIR}")
gtest_discover_tests(pbvrCudaTests TEST_PREFIX "cuda." DISCOVERY_TIMEOUT 60)

# The x86-64-v3 copy of the CPU code loads safely where it cannot run (CheckCpuV3Library.cmake).
# Not in a sanitizer build (./pbvr test --sanitize): ASan gives each library a constructor.
if(TARGET pbvr_cpu_v3 AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  add_test(NAME core.CpuV3LibraryExportsItsTableAloneAndRunsNothingOnLoad
    COMMAND ${CMAKE_COMMAND} -DLIB=$<TARGET_FILE:pbvr_cpu_v3> -DNM=${CMAKE_NM} -DREADELF=${CMAKE_READELF}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckCpuV3Library.cmake)
endif()
