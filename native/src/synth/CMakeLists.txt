autodt_library(autodt_synth skinning.cpp surface_nets.cpp bars.cpp quadruped_body.cpp quadrupeds.cpp builds.cpp pair_io.cpp)
target_link_libraries(autodt_synth PUBLIC autodt_mesh Eigen3::Eigen PRIVATE autodt_io nlohmann_json::nlohmann_json)
