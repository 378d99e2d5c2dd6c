// libFuzzer target: TUM RGB-D's text lists (io/tum_rgbd_reader.h, io/trajectory.h): the same
// bytes read as rgb.txt / depth.txt, accelerometer.txt and a TUM trajectory.
#include "fuzz/fuzz_quiet_log.h"
#include "fuzz/fuzz_input_file.h"
#include "io/trajectory.h"
#include "io/tum_rgbd_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = geoflow::fuzz::write_input_file(data, size, "-list.txt");
  geoflow::fuzz::read_with_each(
      path,
      [](const std::string& p) { geoflow::read_tum_image_list(p); },
      [](const std::string& p) { geoflow::read_tum_accelerometer(p); },
      [](const std::string& p) { geoflow::read_tum_trajectory(p); });
  return 0;
}
