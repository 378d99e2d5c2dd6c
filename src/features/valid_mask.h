// Per-camera validity masks: which pixels may hold keypoints (the model can back-project them,
// e.g. inside a fisheye's image circle, and they keep a margin from the invalid region).
#pragma once

#include <opencv2/core.hpp>

#include "camera/camera_model.h"

namespace geoflow {

// CV_8UC1 mask of the model's image size: 255 where the pixel back-projects (unproject succeeds
// and projecting the bearing returns to within half a pixel) and every pixel within `border`
// pixels (Chebyshev distance) also does and lies inside the image; 0 elsewhere.
// Throws Error for a negative border.
cv::Mat make_valid_mask(const CameraModel& model, int border);

}  // namespace geoflow
