# Google Benchmark micro-benchmarks of the experiment stage: per-tick logging cost on the 1 kHz
# path, and the post-run cost of metrics, CSV writing and t-tests.
add_executable(bench_experiment bench_experiment.cpp)
target_link_libraries(bench_experiment PRIVATE frdac::options frdac::experiment benchmark::benchmark)
