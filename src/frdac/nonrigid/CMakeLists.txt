# Non-rigid stage: BCPD (Bayesian coherent point drift) and BCPD++ (downsampling + GP
# interpolation), and the paper's registration study on the phantom (shared by the CLI commands).
frdac_add_library(nonrigid SOURCES bcpd.cpp bcpd_kernels.cpp phantom_study.cpp
  PUBLIC_DEPS frdac::core Eigen3::Eigen
  PRIVATE_DEPS nanoflann::nanoflann frdac::phantom frdac::registration)
