# proximity: DIBS sphere tree and the tool-capsule / mesh query.
frdac_add_library(proximity
  SOURCES segment_triangle.cpp sphere_tree.cpp proximity_model.cpp capsule_query.cpp synthetic_meshes.cpp
  PUBLIC_DEPS frdac::core Threads::Threads)
# The refit's square roots take non-negative arguments: no errno branch around each one.
set_source_files_properties(sphere_tree.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)

# The benchmark's methods and baselines (CGAL, Embree, FCL when FRDAC_WITH_BASELINES) go into the
# CLI only, through FRDAC_STAGE_TARGETS; they are not installed.
add_subdirectory(baselines)
set(FRDAC_STAGE_TARGETS ${FRDAC_STAGE_TARGETS} frdac::proximity_baselines PARENT_SCOPE)
