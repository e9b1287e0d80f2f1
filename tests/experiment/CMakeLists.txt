frdac_add_test(test_experiment
  SOURCES test_statistics.cpp test_config.cpp test_metrics.cpp test_report.cpp synthetic_study.cpp
  DEPS frdac::experiment)
target_compile_definitions(test_experiment PRIVATE FRDAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
