include(GoogleTest)

# Core unit tests: each asserts against an independent answer (closed form, brute force
# or a naive reference), never against a recorded output of the code under test.
add_executable(pbvrCoreTests
  Core/BricksTest.cpp
  Core/CellWalkTest.cpp
  Core/NormalsTest.cpp
  Core/PredictionTest.cpp
  Core/RayTest.cpp
  Core/RefinementTest.cpp
  Core/RendererTest.cpp
  Core/ShadingTest.cpp
  Core/TraversalTest.cpp
  Core/VolumeTest.cpp)
target_link_libraries(pbvrCoreTests PRIVATE pbvr::cpu GTest::gtest GTest::gtest_main)
target_include_directories(pbvrCoreTests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/Core)
gtest_discover_tests(pbvrCoreTests TEST_PREFIX "core." DISCOVERY_TIMEOUT 60)
