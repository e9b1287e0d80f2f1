frdac_add_test(test_core
  SOURCES test_closest_point.cpp
  DEPS frdac::core)
