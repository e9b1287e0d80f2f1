frdac_add_test(test_experiment
  SOURCES test_statistics.cpp test_config.cpp test_metrics.cpp
  DEPS frdac::experiment)
target_compile_definitions(test_experiment PRIVATE FRDAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
