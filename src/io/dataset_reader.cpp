#include "io/dataset_reader.h"

#include "common/error.h"
#include "io/euroc_reader.h"
#include "io/kitti_odometry_reader.h"
#include "io/tum_rgbd_reader.h"

namespace geoflow {

std::string SyncReport::summary() const {
  std::string text = std::to_string(synchronized_frames) + " synchronized frames, " +
                     std::to_string(dropped.size()) + " camera frames dropped";
  if (!missing_depth.empty()) text += ", " + std::to_string(missing_depth.size()) + " without depth";
  return text;
}

std::unique_ptr<DatasetReader> open_dataset(const std::string& format, const std::string& path,
                                            const DatasetReaderOptions& options) {
  if (format == "euroc") return std::make_unique<EurocReader>(path, options);
  if (format == "tum") return std::make_unique<TumRgbdReader>(path, options);
  if (format == "kitti") return std::make_unique<KittiOdometryReader>(path, options);
  throw InputError(path, "unknown dataset format '" + format + "' (known: euroc, tum, kitti)");
}

}  // namespace geoflow
