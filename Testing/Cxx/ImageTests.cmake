# Regression image tests: PNG baselines in Testing/Data/Baseline/<test>.png.
vtk_add_test_cxx(pbvrMapperCxxTests tests
  TestPredictionBufferSphere.cxx
  TestPredictionBufferRealVolume.cxx
  TestPredictionBufferOpaqueBox.cxx
  TestPredictionBufferParallel.cxx
  TestPredictionBufferExtentOrigin.cxx
  TestPredictionBufferAnisotropic.cxx
  TestPredictionBufferPredictionImage.cxx)
