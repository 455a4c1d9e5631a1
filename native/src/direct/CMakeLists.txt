autodt_library(autodt_direct surface_map.cpp direct_transfer.cpp direct_match.cpp)
target_link_libraries(autodt_direct PUBLIC autodt_core autodt_mesh autodt_acap autodt_match Eigen3::Eigen PRIVATE autodt_eval)
