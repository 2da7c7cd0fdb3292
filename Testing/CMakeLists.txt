# The project's tests. This directory is the VTK mapper module's test directory
# (vtk_module_build adds it), so the C++ image tests can use vtk_add_test_cxx with
# baselines in Data/Baseline.
add_subdirectory(Core)
add_subdirectory(Cxx)
add_subdirectory(Device)
add_subdirectory(Python)
add_subdirectory(ParaView)
