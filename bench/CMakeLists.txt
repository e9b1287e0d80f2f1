# Google Benchmark micro-benchmarks, one executable per stage (bench/<stage>/CMakeLists.txt).
# The end-to-end comparisons against other libraries are the `frdac bench ...` commands.
file(GLOB FRDAC_BENCH_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS FRDAC_BENCH_DIRS)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
