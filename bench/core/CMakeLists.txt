add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE frdac::options frdac::core benchmark::benchmark)
