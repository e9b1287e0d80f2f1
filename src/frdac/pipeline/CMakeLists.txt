frdac_add_library(pipeline
  SOURCES error_bound.cpp supervisor.cpp motion_predictor.cpp pipeline.cpp pipeline_bound.cpp pipeline_teleop.cpp
  PUBLIC_DEPS frdac::core frdac::registration frdac::nonrigid frdac::proximity frdac::control frdac::teleop
  PRIVATE_DEPS fmt::fmt)
