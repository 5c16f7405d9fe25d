// Fuzzes the YAML config loader (config/load.cpp, load_string): any text is either a Config or a
// ConfigError naming the file; an accepted config written back with to_yaml loads to the same
// values.
#include <cstddef>
#include <cstdint>
#include <string>

#include "config/config.hpp"
#include "fuzz/fuzz_support.hpp"

namespace fc = firl::config;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fc::Config cfg;
  try {
    cfg = fc::load_string(text, "fuzz.yaml");
  } catch (const fc::ConfigError& e) {
    const std::string what = e.what();
    firl::fuzz::require(what.rfind("fuzz.yaml:", 0) == 0, "a config error names the file:", what);
    return 0;
  }
  // Accepted: the full config written back reads to the same config.
  const std::string yaml = fc::to_yaml(cfg);
  fc::Config back;
  try {
    back = fc::load_string(yaml, "round-trip.yaml");
  } catch (const fc::ConfigError& e) {
    firl::fuzz::require(false, "to_yaml of an accepted config loads again:", e.what() + ("\n" + yaml));
  }
  firl::fuzz::require(fc::to_yaml(back) == yaml, "to_yaml round trip keeps every value:", yaml);
  return 0;
}
