# Python tests: /usr/bin/python3 (Python3_EXECUTABLE) with ParaView's vtk and this build's
# pbvr package on PYTHONPATH. ctest runs under xvfb-run (./pbvr test).
if(NOT PBVR_PYTHONPATH)
  message(FATAL_ERROR "PBVR_PYTHONPATH must be set before the Testing directory is added")
endif()

set(pbvr_python_tests_dir "${CMAKE_CURRENT_SOURCE_DIR}")
set(pbvr_python_temp_dir "${CMAKE_BINARY_DIR}/Testing/Temporary")

# pbvr_add_python_test(<name> <script> [args...]): the test python.<name>.
function(pbvr_add_python_test name script)
  add_test(NAME python.${name}
    COMMAND "${Python3_EXECUTABLE}" "${pbvr_python_tests_dir}/${script}" ${ARGN})
  set_tests_properties(python.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PBVR_PYTHONPATH}"
    LABELS "pbvr;python"
    TIMEOUT 60)
endfunction()

pbvr_add_python_test(Import TestPythonImport.py)
# Whether the build has the x86-64-v3 copy of the CPU code (CudaCore/CMakeLists.txt).
set_property(TEST python.Import APPEND PROPERTY ENVIRONMENT "PBVR_BUILD_HAS_CPU_V3=$<BOOL:${PBVR_HAVE_CPU_V3}>")
pbvr_add_python_test(RegressionImage TestPythonRegressionImage.py
  -D "${PBVR_DATA_DIR}"
  -B "${CMAKE_SOURCE_DIR}/Testing/Data/Baseline"
  -T "${pbvr_python_temp_dir}")
pbvr_add_python_test(SwapFromGPUMapper TestPythonSwapFromGPUMapper.py
  "${PBVR_DATA_DIR}" "${pbvr_python_temp_dir}")
pbvr_add_python_test(Example TestPythonExample.py
  "${CMAKE_SOURCE_DIR}/Documentation/example.py" "${pbvr_python_temp_dir}")
pbvr_add_python_test(ArraySelection TestPythonArraySelection.py)
pbvr_add_python_test(GhostPieces TestPythonGhostPieces.py "${PBVR_DATA_DIR}")
# ./pbvr bench on small inputs: its JSON fields and their consistency.
pbvr_add_python_test(Bench TestPythonBench.py "${CMAKE_SOURCE_DIR}" "${pbvr_python_temp_dir}")
set_tests_properties(python.Bench PROPERTIES TIMEOUT 180)
