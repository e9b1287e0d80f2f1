# Benchmark harness of `frdac bench proximity` with frdac's own variants, plus the library anchors
# (CGAL, Embree, FCL) when FRDAC_WITH_ANCHORS is ON. Kept out of frdac::proximity so that the
# library itself does not depend on them.
add_library(frdac_proximity_anchors own_methods.cpp proximity_bench.cpp)
add_library(frdac::proximity_anchors ALIAS frdac_proximity_anchors)
target_include_directories(frdac_proximity_anchors PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
target_link_libraries(frdac_proximity_anchors
  PUBLIC frdac::proximity nlohmann_json::nlohmann_json PRIVATE frdac::options)
if(FRDAC_WITH_ANCHORS)
  find_package(CGAL REQUIRED)
  find_package(fcl REQUIRED)
  # CGAL imposes -frounding-math: keep it on the CGAL adapter only.
  add_library(frdac_proximity_anchor_cgal OBJECT anchor_cgal.cpp)
  target_include_directories(frdac_proximity_anchor_cgal PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(frdac_proximity_anchor_cgal PRIVATE frdac::options frdac::proximity CGAL::CGAL)
  target_sources(frdac_proximity_anchors PRIVATE anchor_embree.cpp anchor_fcl.cpp
    $<TARGET_OBJECTS:frdac_proximity_anchor_cgal>)
  target_link_libraries(frdac_proximity_anchors PRIVATE CGAL::CGAL embree fcl)
  target_compile_definitions(frdac_proximity_anchors PRIVATE FRDAC_PROXIMITY_WITH_LIBRARIES=1)
endif()
