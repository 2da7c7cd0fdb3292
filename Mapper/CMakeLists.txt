set(classes
  vtkPredictionBufferFrameStatistics
  vtkPredictionBufferVolumeMapper)

vtk_module_add_module(PBVR::Mapper
  CLASSES ${classes})
# The core is linked privately: the mapper's public headers expose VTK types only.
vtk_module_link(PBVR::Mapper
  PRIVATE
    pbvr::cpu
    OpenEXR::OpenEXR)
