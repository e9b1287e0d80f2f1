# Non-rigid stage: BCPD (Bayesian coherent point drift) and BCPD++ (downsampling + GP
# interpolation).
frdac_add_library(nonrigid SOURCES bcpd.cpp bcpd_kernels.cpp
  PUBLIC_DEPS frdac::core Eigen3::Eigen
  PRIVATE_DEPS nanoflann::nanoflann)
