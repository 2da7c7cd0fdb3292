# Both sides load the plugin: the representation runs where data is rendered (server,
# batch ranks), its proxy and properties live on the client.
paraview_add_plugin(PredictionBufferIsosurface
  REQUIRED_ON_CLIENT
  REQUIRED_ON_SERVER
  VERSION "${PROJECT_VERSION}"
  MODULES PBVR::IsosurfaceRepresentation
  MODULE_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
  XML_DOCUMENTATION OFF)
