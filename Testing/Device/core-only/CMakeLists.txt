# The device check's build: the core, the CPU and CUDA backends, the core and CUDA
# tests and pbvrDeviceBench, without VTK or ParaView (a GPU machine may lack them, and
# this builds in well under a minute on 16 cores). run.sh configures it with
#   cmake -S Testing/Device/core-only -B BUILD -DPBVR_CUDA=ON
# The options mean what they mean in the top-level CMakeLists.txt.
cmake_minimum_required(VERSION 3.20)
project(pbvr_device LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(BUILD_SHARED_LIBS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
include(GNUInstallDirs)

set(PBVR_CUDA ON CACHE STRING "Build the CUDA backend: AUTO, ON or OFF")
set(PBVR_HAVE_CUDA OFF)
if(NOT PBVR_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES "90")
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)
    set(PBVR_HAVE_CUDA ON)
  elseif(PBVR_CUDA STREQUAL "ON")
    message(FATAL_ERROR "PBVR_CUDA=ON but no CUDA compiler (nvcc) was found")
  endif()
endif()
message(STATUS "pbvr device check: CUDA parts ${PBVR_HAVE_CUDA}")

find_package(glm CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(GTest CONFIG REQUIRED)

get_filename_component(PBVR_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../../.." ABSOLUTE)
set(PBVR_DATA_DIR "${PBVR_ROOT}/Data")
enable_testing()
add_subdirectory("${PBVR_ROOT}/CudaCore" CudaCore)
add_subdirectory("${PBVR_ROOT}/Testing/Core" Core)
add_subdirectory("${PBVR_ROOT}/Testing/Device" Device)
