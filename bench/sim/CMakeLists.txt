# Google Benchmark micro-benchmarks of the sim stage (camera frame cost on the paper-size phantom).
if(TARGET frdac_phantom)
  add_executable(bench_sim bench_sim.cpp)
  target_link_libraries(bench_sim PRIVATE frdac::options frdac::sim frdac::phantom benchmark::benchmark)
endif()
