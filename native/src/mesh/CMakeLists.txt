autodt_library(autodt_mesh mesh_io.cpp file_checks.cpp shape_set.cpp mesh_report.cpp part_ties.cpp rigid_parts.cpp)
target_link_libraries(autodt_mesh PUBLIC autodt_core autodt_io Eigen3::Eigen PRIVATE OpenMeshCore)
