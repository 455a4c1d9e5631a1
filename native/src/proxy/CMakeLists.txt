autodt_library(autodt_proxy simplify.cpp carry.cpp proxy_files.cpp)
target_link_libraries(autodt_proxy PUBLIC autodt_core autodt_mesh autodt_acap Eigen3::Eigen PRIVATE autodt_io OpenMeshCore OpenMeshTools)
