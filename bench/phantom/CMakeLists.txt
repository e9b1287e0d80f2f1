add_executable(bench_phantom bench_phantom.cpp)
target_link_libraries(bench_phantom PRIVATE frdac::options frdac::phantom benchmark::benchmark)
