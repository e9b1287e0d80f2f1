# Registration stage: FPFH + TEASER-style robust solver + affine refinement + tracking.
set(FRDAC_REGISTRATION_SOURCES spatial_grid.cpp features.cpp max_clique.cpp robust_solver.cpp affine.cpp tracker.cpp)
frdac_add_library(registration SOURCES ${FRDAC_REGISTRATION_SOURCES}
  PUBLIC_DEPS frdac::core Eigen3::Eigen
  PRIVATE_DEPS nanoflann::nanoflann)
