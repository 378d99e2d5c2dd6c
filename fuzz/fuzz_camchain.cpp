// libFuzzer target: the Kalibr camchain reader (io/calibration.h) on arbitrary YAML bytes.
// A geoflow::Error is the expected answer to bad input; anything else escaping is a finding.
#include "common/error.h"
#include "fuzz/fuzz_quiet_log.h"
#include "fuzz/fuzz_input_file.h"
#include "io/calibration.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = geoflow::fuzz::write_input_file(data, size, "-camchain.yaml");
  try {
    geoflow::read_kalibr_rig_calibration(path);
  } catch (const geoflow::Error&) {
  }
  return 0;
}
