autodt_library(autodt_eval evaluate.cpp)
target_link_libraries(autodt_eval PUBLIC autodt_mesh Eigen3::Eigen)
