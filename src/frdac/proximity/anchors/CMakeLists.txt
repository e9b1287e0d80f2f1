# Comparison anchors of the proximity benchmark (CGAL, Embree, FCL + frdac's own variants).
# Kept out of frdac::proximity so that the library itself does not depend on them.
find_package(CGAL REQUIRED)
find_package(fcl REQUIRED)
# CGAL imposes -frounding-math: keep it on the CGAL adapter only.
add_library(frdac_proximity_anchor_cgal OBJECT anchor_cgal.cpp)
target_include_directories(frdac_proximity_anchor_cgal PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(frdac_proximity_anchor_cgal PRIVATE frdac::options frdac::proximity CGAL::CGAL)
add_library(frdac_proximity_anchors
  own_methods.cpp anchor_embree.cpp anchor_fcl.cpp proximity_bench.cpp
  $<TARGET_OBJECTS:frdac_proximity_anchor_cgal>)
add_library(frdac::proximity_anchors ALIAS frdac_proximity_anchors)
target_include_directories(frdac_proximity_anchors PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
target_link_libraries(frdac_proximity_anchors
  PUBLIC frdac::proximity nlohmann_json::nlohmann_json
  PRIVATE frdac::options CGAL::CGAL embree fcl)
