# bench: the study and benchmark harnesses that span stages (the paper's registration study on the
# phantom, shared by `frdac study registration` and `frdac bench nonrigid`).
frdac_add_library(bench SOURCES phantom_study.cpp
  PUBLIC_DEPS frdac::core frdac::nonrigid Eigen3::Eigen
  PRIVATE_DEPS frdac::phantom frdac::registration)
