autodt_library(autodt_core cancel.cpp threads.cpp)
