// libFuzzer target: KITTI odometry's text files (io/kitti_files.h): the same bytes read as
// calib.txt, times.txt and a poses file.
#include "common/error.h"
#include "fuzz/fuzz_quiet_log.h"
#include "fuzz/fuzz_input_file.h"
#include "io/kitti_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = geoflow::fuzz::write_input_file(data, size, "-kitti.txt");
  try {
    geoflow::read_kitti_calib(path);
  } catch (const geoflow::Error&) {
  }
  try {
    geoflow::read_kitti_times(path);
  } catch (const geoflow::Error&) {
  }
  try {
    geoflow::read_kitti_poses(path);
  } catch (const geoflow::Error&) {
  }
  return 0;
}
