add_executable(bench_registration bench_registration.cpp)
target_link_libraries(bench_registration PRIVATE frdac::options frdac::registration benchmark::benchmark benchmark::benchmark_main)
