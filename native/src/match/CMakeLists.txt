autodt_library(autodt_match gromov_wasserstein.cpp correspondence.cpp)
target_link_libraries(autodt_match PUBLIC autodt_core autodt_acap autodt_lfd Eigen3::Eigen)
