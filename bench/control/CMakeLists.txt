# Google Benchmark micro-benchmarks of the control stage (the end-to-end figures are
# `frdac bench control --json`).
add_executable(bench_control bench_control.cpp)
target_link_libraries(bench_control PRIVATE frdac::options frdac::control benchmark::benchmark)
