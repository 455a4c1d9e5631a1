# Benchmark drivers for scripts/bench-*.sh (built with the project, not installed, not tests).
add_executable(bench_lfd bench_lfd.cpp)
target_link_libraries(bench_lfd PRIVATE autodt_all)
add_executable(bench_correspondence bench_correspondence.cpp)
target_link_libraries(bench_correspondence PRIVATE autodt_all nlohmann_json::nlohmann_json)
