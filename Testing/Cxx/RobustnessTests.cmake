# Issue 6: bad input to the mapper and the mapper at the extremes. They compare renderings
# with each other and check errors, not baseline images.
vtk_add_test_cxx(pbvrMapperCxxTests tests NO_VALID
  TestPredictionBufferBadInput.cxx
  TestPredictionBufferExtremes.cxx)
