autodt_library(autodt_acap topology.cpp features.cpp extractor.cpp reconstructor.cpp roundtrip.cpp)
target_link_libraries(autodt_acap PUBLIC autodt_core autodt_mesh Eigen3::Eigen PRIVATE Threads::Threads)
