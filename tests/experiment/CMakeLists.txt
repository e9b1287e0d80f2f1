frdac_add_test(test_experiment
  SOURCES test_statistics.cpp
  DEPS frdac::experiment)
