set(classes
  vtkPredictionBufferFrameStatistics
  vtkPredictionBufferVolumeMapper)

vtk_module_add_module(PBVR::Mapper
  CLASSES ${classes})
# The core is linked privately: the mapper's public headers expose VTK types only.
# pbvr::cuda is the CUDA backend, or its "not built" stub in a build without CUDA.
vtk_module_link(PBVR::Mapper
  PRIVATE
    pbvr::cpu
    pbvr::cuda
    OpenEXR::OpenEXR)
