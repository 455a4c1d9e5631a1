autodt_library(autodt_io npy.cpp staged_output.cpp)
target_link_libraries(autodt_io PUBLIC autodt_core)
