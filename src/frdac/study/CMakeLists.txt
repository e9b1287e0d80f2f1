# The in-silico world (phantom + deformation, camera, PSM, calibration) and the study runner.
frdac_add_library(study
  SOURCES config_mapping.cpp world.cpp runner.cpp realtime.cpp
  PUBLIC_DEPS frdac::experiment frdac::sim frdac::phantom frdac::pipeline frdac::nonrigid
  PRIVATE_DEPS fmt::fmt Threads::Threads)
