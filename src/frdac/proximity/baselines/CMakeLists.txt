# The methods `frdac bench proximity` compares (its harness: src/frdac/bench/proximity_bench.cpp):
# frdac's own variants, plus the library baselines (CGAL, Embree, FCL) when FRDAC_WITH_BASELINES is
# ON. Kept out of frdac::proximity so that the library itself does not depend on them.
add_library(frdac_proximity_baselines own_methods.cpp)
add_library(frdac::proximity_baselines ALIAS frdac_proximity_baselines)
target_include_directories(frdac_proximity_baselines PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
target_link_libraries(frdac_proximity_baselines
  PUBLIC frdac::proximity nlohmann_json::nlohmann_json PRIVATE frdac::options)
if(FRDAC_WITH_BASELINES)
  find_package(CGAL REQUIRED)
  find_package(fcl REQUIRED)
  # CGAL imposes -frounding-math: keep it on the CGAL adapter only.
  add_library(frdac_proximity_baseline_cgal OBJECT baseline_cgal.cpp)
  target_include_directories(frdac_proximity_baseline_cgal PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(frdac_proximity_baseline_cgal PRIVATE frdac::options frdac::proximity CGAL::CGAL)
  target_sources(frdac_proximity_baselines PRIVATE baseline_embree.cpp baseline_fcl.cpp
    $<TARGET_OBJECTS:frdac_proximity_baseline_cgal>)
  target_link_libraries(frdac_proximity_baselines PRIVATE CGAL::CGAL embree fcl)
  # PUBLIC: the harness (bench/proximity_bench.cpp) runs the library methods only when they exist.
  target_compile_definitions(frdac_proximity_baselines PUBLIC FRDAC_PROXIMITY_WITH_LIBRARIES=1)
endif()
