include(GoogleTest)

# Core unit tests: each asserts against an independent answer (closed form, brute force
# or a naive reference), never against a recorded output of the code under test.
add_executable(pbvrCoreTests
  BricksTest.cpp
  CellWalkTest.cpp
  NormalsTest.cpp
  PredictionTest.cpp
  RayTest.cpp
  RefinementTest.cpp
  RendererTest.cpp
  ShadingTest.cpp
  TraversalTest.cpp
  VolumeTest.cpp)
target_link_libraries(pbvrCoreTests PRIVATE pbvr::cpu GTest::gtest GTest::gtest_main)
target_include_directories(pbvrCoreTests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(pbvrCoreTests TEST_PREFIX "core." DISCOVERY_TIMEOUT 60)
