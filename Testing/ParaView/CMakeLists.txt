# ParaView tests of the plugin: pvbatch, a pvpython client with a loopback pvserver, and
# two MPI ranks. ctest runs under xvfb-run (./pbvr test). Each test loads the plugin from
# PBVR_PLUGIN_DIR itself (LoadPlugin), and `import pbvr` comes from PBVR_PYTHONPATH.
find_program(PBVR_PVBATCH pvbatch REQUIRED)
find_program(PBVR_PVPYTHON pvpython REQUIRED)
find_program(PBVR_PVSERVER pvserver REQUIRED)
find_program(PBVR_MPIEXEC mpiexec REQUIRED)

set(pbvr_pv_dir "${CMAKE_CURRENT_SOURCE_DIR}")
set(pbvr_pv_baselines "${CMAKE_CURRENT_SOURCE_DIR}/Baseline")
set(pbvr_pv_temp "${CMAKE_BINARY_DIR}/Testing/Temporary")

# pbvr_add_paraview_test(<name> <command...>): the test paraview.<name>.
function(pbvr_add_paraview_test name)
  add_test(NAME paraview.${name} COMMAND ${ARGN})
  set_tests_properties(paraview.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PBVR_PYTHONPATH}"
    LABELS "pbvr;paraview"
    TIMEOUT 180)
endfunction()

pbvr_add_paraview_test(PVBatchIsosurface
  "${PBVR_PVBATCH}" "${pbvr_pv_dir}/TestPVBatchIsosurface.py"
  "${PBVR_PLUGIN_DIR}" "${PBVR_DATA_DIR}" "${pbvr_pv_baselines}" "${pbvr_pv_temp}")
pbvr_add_paraview_test(Properties
  "${PBVR_PVBATCH}" "${pbvr_pv_dir}/TestPVProperties.py" "${PBVR_PLUGIN_DIR}")
pbvr_add_paraview_test(ClientServer
  "${PBVR_PVPYTHON}" "${pbvr_pv_dir}/TestPVClientServer.py"
  --pvserver "${PBVR_PVSERVER}" --mpiexec "${PBVR_MPIEXEC}"
  "${PBVR_PLUGIN_DIR}" "${PBVR_DATA_DIR}" "${pbvr_pv_baselines}" "${pbvr_pv_temp}")
pbvr_add_paraview_test(MPI2
  "${Python3_EXECUTABLE}" "${pbvr_pv_dir}/TestPVBatchMPI.py"
  --pvbatch "${PBVR_PVBATCH}" --mpiexec "${PBVR_MPIEXEC}"
  "${PBVR_PLUGIN_DIR}" "${PBVR_DATA_DIR}" "${pbvr_pv_temp}")
