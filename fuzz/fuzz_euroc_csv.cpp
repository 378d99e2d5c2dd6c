// libFuzzer target: EuRoC's CSV files (io/euroc_csv.h, io/trajectory.h): the same bytes read as
// an image list, as IMU samples and as ground truth. Only geoflow::Error may escape a reader.
#include "fuzz/fuzz_quiet_log.h"
#include "fuzz/fuzz_input_file.h"
#include "io/euroc_csv.h"
#include "io/trajectory.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = geoflow::fuzz::write_input_file(data, size, "-data.csv");
  geoflow::fuzz::read_with_each(
      path,
      [](const std::string& p) { geoflow::read_euroc_image_csv(p); },
      [](const std::string& p) { geoflow::read_euroc_imu_csv(p); },
      [](const std::string& p) { geoflow::read_euroc_groundtruth(p); });
  return 0;
}
