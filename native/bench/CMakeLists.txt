# Benchmark drivers for scripts/bench-*.sh (built with the project, not installed, not tests).
add_executable(bench_lfd bench_lfd.cpp)
target_link_libraries(bench_lfd PRIVATE autodt_all)
