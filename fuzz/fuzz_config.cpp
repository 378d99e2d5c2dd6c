// libFuzzer target: the system configuration YAML (io/config.h), parsed from memory and
// validated as `run --config` does.
#include "common/error.h"
#include "fuzz/fuzz_quiet_log.h"
#include "io/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const geoflow::SystemConfig config = geoflow::parse_system_config(text, "fuzz-config.yaml");
    geoflow::validate_system_config(config);
  } catch (const geoflow::Error&) {
  }
  return 0;
}
