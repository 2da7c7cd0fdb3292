# The traversal core: header-only host+device code (pbvr::core) and the CPU backend
# library (pbvr::cpu, oneTBB).
add_library(pbvr_core INTERFACE)
add_library(pbvr::core ALIAS pbvr_core)
target_include_directories(pbvr_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pbvr_core INTERFACE glm::glm)
# GLM's vector and matrix operators always inlined: left to the compiler, its small matrix
# products were calls in the per-pixel code (9 % of a predicted frame, measured).
target_compile_definitions(pbvr_core INTERFACE GLM_FORCE_INLINE)
target_compile_features(pbvr_core INTERFACE cxx_std_17)

add_library(pbvr_cpu
  src/CpuRenderer.cpp
  src/CpuKernels.cpp
  src/PredictionBuffer.cpp
  src/VolumeBricks.cpp)
add_library(pbvr::cpu ALIAS pbvr_cpu)
target_link_libraries(pbvr_cpu PUBLIC pbvr_core TBB::tbb)
# The per-pixel code's helpers are inline functions and template instances; exported from a
# shared library, every call to one that is not inlined goes through the PLT. Hidden, and
# bound inside the library, they are direct calls.
set_target_properties(pbvr_cpu PROPERTIES POSITION_INDEPENDENT_CODE ON VISIBILITY_INLINES_HIDDEN ON)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_link_options(pbvr_cpu PRIVATE "LINKER:-Bsymbolic-functions")
endif()
target_compile_options(pbvr_cpu PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra>)

# Run-time dispatch (CpuKernels.h): a second copy of the per-pixel code for x86-64-v3, in
# a library of its own whose version script exports only its table. The copies' inline
# functions have the same names; in one library the linker would keep one of each, and
# the baseline copy could end up calling AVX2 code. Here each library keeps its own.
# Fused multiply-adds are what pays (without them the copy ran 8 % fewer instructions
# and took no less time): the copies' frames differ in the last bits, as CUDA's do.
set(PBVR_HAVE_CPU_V3 OFF)
if(PBVR_CPU_DISPATCH AND NOT PBVR_CPU_ARCH AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$" AND
    CMAKE_CXX_COMPILER_ID MATCHES "^(GNU|Clang)$" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  set(PBVR_HAVE_CPU_V3 ON)
  add_library(pbvr_cpu_v3 SHARED src/CpuKernels.cpp)
  target_link_libraries(pbvr_cpu_v3 PRIVATE pbvr_core TBB::tbb)
  target_compile_definitions(pbvr_cpu_v3 PRIVATE PBVR_CPU_V3_COPY)
  target_compile_options(pbvr_cpu_v3 PRIVATE -march=x86-64-v3 -Wall -Wextra)
  set(map "${CMAKE_CURRENT_SOURCE_DIR}/src/CpuKernelsV3.map")
  target_link_options(pbvr_cpu_v3 PRIVATE "LINKER:--version-script=${map}")
  set_target_properties(pbvr_cpu_v3 PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON LINK_DEPENDS "${map}")
  target_link_libraries(pbvr_cpu PRIVATE pbvr_cpu_v3)
  target_compile_definitions(pbvr_cpu PRIVATE PBVR_HAVE_CPU_V3)
  install(TARGETS pbvr_cpu_v3 EXPORT PBVR)
endif()
set(PBVR_HAVE_CPU_V3 ${PBVR_HAVE_CPU_V3} PARENT_SCOPE)
message(STATUS "pbvr: x86-64-v3 copy of the CPU code, chosen at run time: ${PBVR_HAVE_CPU_V3}")

# The CUDA backend (pbvr::cuda, pbvr/CudaRenderer.h). Its header is plain C++, so the
# mapper and the tests link this library in every build: with CUDA it is the renderer
# (and the proof that the whole core compiles for the device), without it a stub that
# answers "not built".
if(PBVR_HAVE_CUDA)
  find_package(CUDAToolkit REQUIRED)
  add_library(pbvr_cuda src/CudaRenderer.cu)
  target_link_libraries(pbvr_cuda PUBLIC pbvr_cpu PRIVATE CUDA::cudart)
  # 20012: GLM's defaulted constructors carry host/device annotations nvcc ignores.
  target_compile_options(pbvr_cuda PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:-diag-suppress=20012 --expt-relaxed-constexpr>)
else()
  add_library(pbvr_cuda src/CudaRendererStub.cpp)
  target_link_libraries(pbvr_cuda PUBLIC pbvr_cpu)
  target_compile_options(pbvr_cuda PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra>)
endif()
add_library(pbvr::cuda ALIAS pbvr_cuda)
set_target_properties(pbvr_cuda PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Installed with the mapper module, which links the CPU and CUDA backends.
install(TARGETS pbvr_core pbvr_cpu pbvr_cuda EXPORT PBVR)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
