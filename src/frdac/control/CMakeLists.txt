# AC enforcement: the dissipative (energy-redirection) controller, the hybrid force-position
# controller / virtual surgeon of Algorithm 1, and Rydén's proxy baseline (docs/control.md).
frdac_add_library(control
  SOURCES dissipative_controller.cpp dupont.cpp virtual_surgeon.cpp ryden_proxy.cpp passivity.cpp
  PUBLIC_DEPS frdac::core Eigen3::Eigen
  PRIVATE_DEPS nanoflann::nanoflann)
