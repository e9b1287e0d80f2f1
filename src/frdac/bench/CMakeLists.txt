# bench: the study and benchmark harnesses that span stages, each returning its JSON record to the
# thin CLI command that runs it: the paper's registration study on the phantom (`frdac study
# registration`, `frdac bench nonrigid`), the registration and the control benchmarks (`frdac bench
# registration`, `frdac bench control`), and the proximity benchmark (`frdac bench proximity`).
frdac_add_library(bench SOURCES phantom_study.cpp registration_study.cpp registration_bench.cpp control_bench.cpp
  PUBLIC_DEPS frdac::core frdac::nonrigid frdac::registration frdac::sim Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS frdac::phantom frdac::study frdac::control frdac::experiment fmt::fmt)
# The proximity benchmark links the libraries it compares (proximity/baselines: CGAL, Embree, FCL),
# which are not installed: its own target, for the CLI and bench/proximity only.
add_library(frdac_bench_proximity proximity_bench.cpp)
add_library(frdac::bench_proximity ALIAS frdac_bench_proximity)
target_include_directories(frdac_bench_proximity PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
target_link_libraries(frdac_bench_proximity PUBLIC frdac::proximity nlohmann_json::nlohmann_json
  PRIVATE frdac::options frdac::proximity_baselines)
set(FRDAC_STAGE_TARGETS ${FRDAC_STAGE_TARGETS} frdac::bench_proximity PARENT_SCOPE)
