// libFuzzer target: KITTI odometry's text files (io/kitti_files.h): the same bytes read as
// calib.txt, times.txt and a poses file.
#include "fuzz/fuzz_quiet_log.h"
#include "fuzz/fuzz_input_file.h"
#include "io/kitti_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = geoflow::fuzz::write_input_file(data, size, "-kitti.txt");
  geoflow::fuzz::read_with_each(
      path,
      [](const std::string& p) { geoflow::read_kitti_calib(p); },
      [](const std::string& p) { geoflow::read_kitti_times(p); },
      [](const std::string& p) { geoflow::read_kitti_poses(p); });
  return 0;
}
