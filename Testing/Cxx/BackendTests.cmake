# Backend selection (AUTO / CPU / CUDA): runs without a GPU (the CPU fallback and its
# reason) and, on a GPU machine, checks that CUDA is chosen and agrees with the CPU.
vtk_add_test_cxx(pbvrMapperCxxTests tests NO_VALID
  TestPredictionBufferBackend.cxx)
