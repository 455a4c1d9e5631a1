autodt_library(autodt_vcgan mesh_conv.cpp adam.cpp networks.cpp)
target_link_libraries(autodt_vcgan PUBLIC autodt_core autodt_mesh PRIVATE ${TORCH_LIBRARIES})
