add_executable(bench_nonrigid bench_bcpd.cpp)
target_link_libraries(bench_nonrigid PRIVATE frdac::options frdac::nonrigid benchmark::benchmark)
