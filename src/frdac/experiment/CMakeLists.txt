# experiment: study configuration (YAML), per-tick logs and per-run metrics, statistics, summary.json.
frdac_add_library(experiment
  SOURCES config.cpp statistics.cpp metrics.cpp
  PUBLIC_DEPS frdac::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS yaml-cpp fmt::fmt)
