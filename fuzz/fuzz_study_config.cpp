// libFuzzer harness: the YAML study configuration (frdac::experiment::parse_study_config).
// ConfigError is the expected outcome for malformed input (config.hpp: nothing else throws).
// Invariants for a config that parses: experiment::validate accepts it (the parser validates), and
// it survives the save/parse round trip: parse_study_config(to_yaml(c)) == c.

#include <cstddef>
#include <cstdint>
#include <string>

#include "frdac/experiment/config.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace ex = frdac::experiment;
  const std::string text(reinterpret_cast<const char*>(data), size);
  ex::StudyConfig cfg;
  try {
    cfg = ex::parse_study_config(text, "<fuzz>");
  } catch (const ex::ConfigError&) {
    return 0;
  }
  FRDAC_FUZZ_CHECK(ex::validate(cfg).empty());
  const std::string yaml = ex::to_yaml(cfg);
  ex::StudyConfig again;
  try {
    again = ex::parse_study_config(yaml, "<to_yaml>");
  } catch (const ex::ConfigError& e) {
    std::fprintf(stderr, "invariant violated: the saved config does not parse: %s\n", e.what());
    std::abort();
  }
  FRDAC_FUZZ_CHECK(again == cfg);
  return 0;
}
