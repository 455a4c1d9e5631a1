autodt_library(autodt_core cancel.cpp memory.cpp threads.cpp)
