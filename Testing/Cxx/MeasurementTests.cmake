# Tests that measure (depth against flying edges, rotation accuracy, invalidation, EXR).
vtk_add_test_cxx(pbvrMapperCxxTests tests
  )
