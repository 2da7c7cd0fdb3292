# Tests that measure (depth against flying edges, rotation accuracy, invalidation, EXR).
# They compare renderings with each other, not with baseline images.
vtk_add_test_cxx(pbvrMapperCxxTests tests NO_VALID
  TestPredictionBufferDepthVsFlyingEdges.cxx
  TestPredictionBufferEXR.cxx
  TestPredictionBufferInvalidation.cxx
  TestPredictionBufferRotation.cxx)
