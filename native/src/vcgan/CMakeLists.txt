autodt_library(autodt_vcgan allocator.cpp mesh_conv.cpp adam.cpp networks.cpp stages.cpp features.cpp model_files.cpp hyper.cpp
               train.cpp model.cpp)
target_link_libraries(autodt_vcgan PUBLIC autodt_core autodt_mesh PRIVATE autodt_io ${TORCH_LIBRARIES}
                      nlohmann_json::nlohmann_json)
