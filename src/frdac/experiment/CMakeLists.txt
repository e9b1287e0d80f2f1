# experiment: study configuration (YAML), per-tick logs and per-run metrics, statistics,
# summary.json, and the bridge to scripts/report.py.
frdac_add_library(experiment
  SOURCES ablation.cpp config.cpp config_validate.cpp config_yaml.cpp deviations.cpp statistics.cpp metrics.cpp summary.cpp report.cpp
  PUBLIC_DEPS frdac::core frdac::sim frdac::control frdac::pipeline nlohmann_json::nlohmann_json
  PRIVATE_DEPS yaml-cpp fmt::fmt)
target_compile_definitions(frdac_experiment PRIVATE
  FRDAC_REPORT_SCRIPT_PATH="${PROJECT_SOURCE_DIR}/scripts/report.py")
