autodt_library(autodt_eval evaluate.cpp contact_sheet.cpp nearest_lfd.cpp pca_baseline.cpp)
target_link_libraries(autodt_eval PUBLIC autodt_mesh autodt_render autodt_lfd autodt_acap Eigen3::Eigen)
