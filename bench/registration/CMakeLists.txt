add_executable(bench_registration bench_registration.cpp)
target_link_libraries(bench_registration PRIVATE frdac::options frdac::registration benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(bench_registration PRIVATE FRDAC_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
