// Builds camera models from configuration values (type name, image size, intrinsics, distortion),
// validating every value, and describes a model in one line for logs.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "camera/camera_model.h"

namespace geoflow {

// type: "pinhole-radtan" (distortion: none, k1 k2 p1 p2, or k1 k2 p1 p2 k3) or "kannala-brandt"
// (distortion: k1 k2 k3 k4); intrinsics: fx fy cx cy. Throws geoflow::Error naming the bad value
// for NaN/inf, fx/fy <= 0, cx/cy far outside the image, width/height <= 0, a wrong number of
// coefficients or an unknown type.
std::shared_ptr<CameraModel> make_camera_model(const std::string& type, int width, int height,
                                               const std::vector<double>& intrinsics,
                                               const std::vector<double>& distortion);

// Same, with a field-of-view limit in radians (0 = automatic), e.g. a fisheye lens's image circle.
std::shared_ptr<CameraModel> make_camera_model(const std::string& type, int width, int height,
                                               const std::vector<double>& intrinsics,
                                               const std::vector<double>& distortion,
                                               double max_half_fov);

// The type names make_camera_model accepts.
std::vector<std::string> camera_model_types();

// One line: type, size, intrinsics, named distortion coefficients and the field of view, e.g.
// "pinhole-radtan 752x480 fx=458.654 fy=457.296 cx=367.215 cy=248.375 k1=-0.28340811 ... fov=...deg".
std::string describe(const CameraModel& model);

}  // namespace geoflow
