# Development driver of the proximity benchmark harness on the built-in procedural aorta
# (the full comparison is `frdac bench proximity`), plus Google Benchmark micro-benchmarks.
add_executable(bench_proximity_kernels bench_kernels.cpp)
target_link_libraries(bench_proximity_kernels PRIVATE frdac::options frdac::proximity benchmark::benchmark)
if(TARGET frdac::proximity_anchors)
  add_executable(bench_proximity_dev bench_dev.cpp)
  target_link_libraries(bench_proximity_dev PRIVATE frdac::options frdac::proximity_anchors)
endif()
