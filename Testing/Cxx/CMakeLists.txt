# VTK regression and measurement tests of the mapper on the CPU path (Mesa under Xvfb
# in CI). Each group of tests lives in its own list file; all build one executable.
set(tests)
include(${CMAKE_CURRENT_SOURCE_DIR}/ImageTests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/MeasurementTests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/RobustnessTests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/BackendTests.cmake)
vtk_test_cxx_executable(pbvrMapperCxxTests tests RENDERING_FACTORY)
# TestPredictionBufferEXR reads the mapper's files back with OpenEXR.
target_link_libraries(pbvrMapperCxxTests PRIVATE OpenEXR::OpenEXR)
target_compile_definitions(pbvrMapperCxxTests PRIVATE
  PBVR_DATA_DIR="${PBVR_DATA_DIR}" PBVR_SHARED_DATA_DIR="${PBVR_SHARED_DATA_DIR}"
  PBVR_HAVE_CUDA=$<BOOL:${PBVR_HAVE_CUDA}>)
