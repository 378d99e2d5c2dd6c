// Reader for KITTI odometry sequences (dataset/sequences/NN): the rectified gray stereo pair
// image_0/ image_1/, calib.txt, times.txt, and ground truth from dataset/poses/NN.txt; no IMU.
#pragma once

#include <string>

#include "io/file_dataset_reader.h"
#include "io/kitti_files.h"

namespace geoflow {

// Layout: DIR/calib.txt (P0, P1; P2, P3 and Tr are not used), DIR/times.txt (seconds per frame),
// DIR/image_0/000000.png ... and DIR/image_1/ with the same names, one pair per time. The rig is
// two undistorted pinholes with fx, fy, cx, cy from P0 and P1 and the image size of the first
// left image; the body frame is cam0's (T_b_c0 = I, there is no IMU), cam1 sits at the centre
// P1 gives, (b, 0, 0) with b = -P1[0,3] / P1[0,0] (~0.54 m on KITTI). Ground truth (T_w_c0 =
// T_w_b) is read from DIR/../../poses/NN.txt when that file exists, stamped with times.txt.
// Throws InputError naming the file (and line) for a missing or malformed calib.txt or
// times.txt, an image count in image_0/ or image_1/ other than the number of times, a missing
// image, a poses file with a malformed row or another row count; an image of another size than
// the first is reported by next().
class KittiOdometryReader : public FileDatasetReader {
 public:
  explicit KittiOdometryReader(const std::string& sequence_dir, const DatasetReaderOptions& options = {});

  std::string format() const override { return "kitti"; }
  const KittiCalibration& kitti_calibration() const { return kitti_calibration_; }
  // The poses file used as ground truth, "" when none was found.
  const std::string& ground_truth_file() const { return ground_truth_file_; }

 private:
  KittiCalibration kitti_calibration_;
  std::string ground_truth_file_;
};

}  // namespace geoflow
