# The device check's driver (run.sh runs it): CPU/CUDA agreement on orbits and the frame
# time table. Built in every build, so CI compiles and links it; without a device it
# runs its CPU half and says that the GPU half was skipped.
find_package(ZLIB REQUIRED)
add_executable(pbvrDeviceBench pbvrDeviceBench.cpp)
target_link_libraries(pbvrDeviceBench PRIVATE pbvr::cuda ZLIB::ZLIB)
target_include_directories(pbvrDeviceBench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../Core)
target_compile_definitions(pbvrDeviceBench PRIVATE PBVR_DATA_DIR="${PBVR_DATA_DIR}")
