// Checks every camera model's constructor runs on its parameters (image size, focal lengths,
// principal point, distortion coefficients, field-of-view limit), throwing messages that name the value.
#pragma once

#include <string>
#include <vector>

namespace geoflow {

// Number formatting used in every camera message (10 significant digits, "nan"/"inf" spelled out).
std::string format_camera_value(double value);

// Throws geoflow::Error "<model> camera: ..." when width/height <= 0 (or absurdly large), fx/fy
// are not finite, <= 0 or implausible for the image size (outside side/20 .. 1000 x side, the
// larger side; or more than a factor of 4 apart), or cx/cy are not finite or lie outside the image.
void validate_pinhole_intrinsics(const std::string& model, int width, int height, double fx,
                                 double fy, double cx, double cy);

// Throws when any coefficient is NaN or infinite, naming it with names[i].
void validate_coefficients(const std::string& model, const std::vector<double>& coefficients,
                           const std::vector<std::string>& names);

// Throws unless max_half_fov is 0 (automatic) or finite and inside (0, limit].
void validate_max_half_fov(const std::string& model, double max_half_fov, double limit);

}  // namespace geoflow
