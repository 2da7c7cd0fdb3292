# A developer's driver of the core alone (coredriver.cpp says how to use it), built with the
# project so that it keeps compiling: the same libraries as the product, so its instruction
# counts are the product's.
add_executable(pbvr_coredriver coredriver.cpp)
target_link_libraries(pbvr_coredriver PRIVATE pbvr::cpu VTK::IOXML VTK::RenderingCore VTK::CommonCore)
