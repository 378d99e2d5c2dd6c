#include "io/kitti_odometry_reader.h"

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "io/file_checks.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

std::string frame_name(std::size_t i) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06zu.png", i);
  return name;
}

std::size_t count_png_files(const fs::path& dir) {
  std::size_t n = 0;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec) && e.path().extension() == ".png") ++n;
  }
  if (ec) throw InputError(dir.string(), "cannot list the folder: " + ec.message());
  return n;
}

cv::Size first_image_size(const fs::path& file) {
  cv::Mat image;
  try {
    image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(file.string(), std::string("cannot decode image: ") + e.what());
  }
  if (image.empty()) throw InputError(file.string(), "cannot read image (corrupt or not a supported image format)");
  return image.size();
}

}  // namespace

KittiOdometryReader::KittiOdometryReader(const std::string& sequence_dir, const DatasetReaderOptions& options)
    : FileDatasetReader(sequence_dir, options) {
  const fs::path dir(sequence_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(sequence_dir, "dataset folder not found");
  const fs::path calib_file = dir / "calib.txt";
  const fs::path times_file = dir / "times.txt";
  if (!is_file(calib_file)) throw InputError(calib_file.string(), "not a KITTI odometry sequence: calib.txt not found");
  if (!is_file(times_file)) throw InputError(times_file.string(), "not a KITTI odometry sequence: times.txt not found");

  kitti_calibration_ = read_kitti_calib(calib_file.string());
  const std::vector<int64_t> times = read_kitti_times(times_file.string());

  // Images: NNNNNN.png for every time in both folders, and nothing more.
  const std::size_t num_cameras = 2;
  std::vector<fs::path> image_dirs;
  for (std::size_t k = 0; k < num_cameras; ++k) {
    const fs::path image_dir = dir / ("image_" + std::to_string(k));
    if (!fs::is_directory(image_dir, ec)) {
      throw InputError(image_dir.string(), "folder not found (a KITTI odometry sequence has image_0/ and image_1/)");
    }
    for (std::size_t i = 0; i < times.size(); ++i) {
      const fs::path file = image_dir / frame_name(i);
      if (!is_file(file)) {
        throw InputError(file.string(), "image file not found (" + times_file.string() + " has " +
                                            std::to_string(times.size()) + " times: " + frame_name(0) + " to " +
                                            frame_name(times.size() - 1) + " expected)");
      }
    }
    const std::size_t count = count_png_files(image_dir);
    if (count != times.size()) {
      throw InputError(image_dir.string(), "has " + std::to_string(count) + " PNG images but " + times_file.string() +
                                               " has " + std::to_string(times.size()) + " times");
    }
    image_dirs.push_back(image_dir);
  }

  // Rig: rectified, undistorted pinholes; every image must have the first left image's size.
  const cv::Size size = first_image_size(image_dirs[0] / frame_name(0));
  const Eigen::Vector3d c0 = kitti_calibration_.cameras[0].center();
  std::vector<RigCamera> cameras;
  for (std::size_t k = 0; k < num_cameras; ++k) {
    const KittiRectifiedCamera& p = kitti_calibration_.cameras[k];
    RigCamera camera;
    camera.name = "cam" + std::to_string(k);
    try {
      camera.model =
          make_camera_model("pinhole-radtan", size.width, size.height, {p.fx(), p.fy(), p.cx(), p.cy()}, {});
    } catch (const InputError&) {
      throw;
    } catch (const Error& e) {
      throw InputError(calib_file.string(), p.key + ": " + e.what(), p.line);
    }
    // Rectified cameras share cam0's orientation; the body frame is cam0's.
    camera.T_b_c = SE3(Eigen::Quaterniond::Identity(), p.center() - c0);
    cameras.push_back(camera);
  }
  calibration_.rig = Rig(cameras);
  calibration_.timeshift_cam_imu_ns.assign(num_cameras, 0);
  calibration_.rostopics.assign(num_cameras, "");

  for (std::size_t i = 0; i < times.size(); ++i) {
    FrameFiles f;
    f.t_ns = times[i];
    f.camera_t_ns.assign(num_cameras, times[i]);
    for (const fs::path& image_dir : image_dirs) f.images.push_back((image_dir / frame_name(i)).string());
    frames_.push_back(std::move(f));
  }

  ground_truth_file_ = kitti_poses_for_sequence(sequence_dir);
  if (!ground_truth_file_.empty()) {
    ground_truth_ = read_kitti_trajectory(ground_truth_file_, times_file.string());
    spdlog::info("{}: ground truth from {}", sequence_dir, ground_truth_file_);
  }
  spdlog::info("{}: KITTI odometry, {} stereo pairs {}x{}, baseline {:.4f} m", sequence_dir, times.size(),
               size.width, size.height, (cameras[1].T_b_c.translation() - cameras[0].T_b_c.translation()).norm());
  finalize();
}

}  // namespace geoflow
