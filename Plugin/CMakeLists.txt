# The ParaView plugin: a "Prediction Buffer Isosurface" representation for image data.
# Added after the mapper module is built: the plugin's representation module depends
# on PBVR::Mapper and links it (the mapper is not compiled a second time).
paraview_plugin_scan(
  PLUGIN_FILES "${CMAKE_CURRENT_SOURCE_DIR}/PredictionBufferIsosurface/paraview.plugin"
  PROVIDES_PLUGINS pbvr_plugins
  ENABLE_BY_DEFAULT ON
  HIDE_PLUGINS_FROM_CACHE ON)

# The plugin library lands in ${PBVR_PLUGIN_DIR}
# (${CMAKE_BINARY_DIR}/lib/paraview-plugins/PredictionBufferIsosurface/, set in the
# top-level CMakeLists.txt), the folder `./pbvr pvbatch` and `./pbvr paraview` put on
# PV_PLUGIN_PATH.
paraview_plugin_build(
  PLUGINS ${pbvr_plugins}
  RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY_SUBDIRECTORY "paraview-plugins")
