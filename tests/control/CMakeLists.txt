frdac_add_test(test_control
  SOURCES test_dissipative.cpp
  DEPS frdac::control)
