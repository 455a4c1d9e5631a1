autodt_library(autodt_lfd lfd.cpp lfd_cameras.cpp lfd_features.cpp lfd_contour.cpp lfd_distance.cpp)
target_link_libraries(autodt_lfd PUBLIC autodt_core autodt_io autodt_mesh autodt_render Eigen3::Eigen
                                 PRIVATE Threads::Threads)
