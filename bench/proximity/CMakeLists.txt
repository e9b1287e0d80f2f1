# Development driver of the proximity benchmark harness (the full comparison with the machine line
# is `frdac bench proximity`), plus Google Benchmark micro-benchmarks of the kernels and refit.
add_executable(bench_proximity_kernels bench_kernels.cpp)
target_link_libraries(bench_proximity_kernels PRIVATE frdac::options frdac::proximity benchmark::benchmark)
if(TARGET frdac::bench_proximity)
  add_executable(bench_proximity_dev bench_dev.cpp)
  target_link_libraries(bench_proximity_dev PRIVATE frdac::options frdac::bench_proximity)
  if(TARGET frdac::phantom)
    target_link_libraries(bench_proximity_dev PRIVATE frdac::phantom)
    target_compile_definitions(bench_proximity_dev PRIVATE FRDAC_HAVE_PHANTOM=1)
  endif()
endif()
