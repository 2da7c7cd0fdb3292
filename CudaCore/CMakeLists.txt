# The traversal core: header-only host+device code (pbvr::core) and the CPU backend
# library (pbvr::cpu, oneTBB).
add_library(pbvr_core INTERFACE)
add_library(pbvr::core ALIAS pbvr_core)
target_include_directories(pbvr_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pbvr_core INTERFACE glm::glm)
target_compile_features(pbvr_core INTERFACE cxx_std_17)

add_library(pbvr_cpu
  src/CpuRenderer.cpp
  src/PredictionBuffer.cpp
  src/VolumeBricks.cpp)
add_library(pbvr::cpu ALIAS pbvr_cpu)
target_link_libraries(pbvr_cpu PUBLIC pbvr_core TBB::tbb)
set_target_properties(pbvr_cpu PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(pbvr_cpu PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra>)

# Installed with the mapper module, which links the CPU backend.
install(TARGETS pbvr_core pbvr_cpu EXPORT PBVR)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(PBVR_HAVE_CUDA)
  # Proof that the core compiles for the device; the CUDA backend grows from here.
  add_library(pbvr_cuda_check OBJECT src/CoreCompileCheck.cu)
  target_link_libraries(pbvr_cuda_check PRIVATE pbvr_core)
  target_compile_options(pbvr_cuda_check PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:-diag-suppress=20012 --expt-relaxed-constexpr>)
endif()
