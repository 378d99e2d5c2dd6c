#include "camera/intrinsics_validation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.h"

namespace geoflow {
namespace {

// Larger images than this are a configuration mistake (e.g. a focal length typed as a size).
constexpr int kMaxImageSide = 100000;

[[noreturn]] void fail(const std::string& model, const std::string& message) {
  throw Error(model + " camera: " + message);
}

void require_positive_finite(const std::string& model, const char* name, double value) {
  if (!std::isfinite(value)) fail(model, std::string(name) + " is not finite (" + format_camera_value(value) + ")");
  if (value <= 0.0) fail(model, std::string(name) + " must be > 0, got " + format_camera_value(value));
}

void require_principal_point(const std::string& model, const char* name, double value, int size,
                             const char* size_name) {
  if (!std::isfinite(value)) fail(model, std::string(name) + " is not finite (" + format_camera_value(value) + ")");
  // Cropped or shifted sensors put the principal point off-centre, but inside the image (pixel
  // centres at integers: the image spans -0.5 .. size - 0.5).
  const double lo = -0.5;
  const double hi = size - 0.5;
  if (value < lo || value > hi) {
    fail(model, std::string(name) + " = " + format_camera_value(value) + " is outside the image (" +
                    size_name + " " + std::to_string(size) + ", allowed " + format_camera_value(lo) +
                    " .. " + format_camera_value(hi) + ")");
  }
}

// A focal length the image size makes absurd: below side / 20 a pinhole would see more than
// 169 deg across the image (a fisheye's equidistant angle at the edge more than 10 rad); above
// 1000 x side less than 0.06 deg. Both are a typo or a unit mistake, and would overflow the pixel
// figures derived from the focal length (search radii, pyramid sizes).
void require_plausible_focal(const std::string& model, const char* name, double focal, int width, int height) {
  const double side = std::max(width, height);
  const double lo = side / 20.0;
  const double hi = side * 1000.0;
  if (focal < lo || focal > hi) {
    const double fov_deg = 2.0 * std::atan(0.5 * side / focal) * 180.0 / M_PI;
    fail(model, std::string(name) + " = " + format_camera_value(focal) + " px is implausible for a " +
                    std::to_string(width) + "x" + std::to_string(height) + " image (a pinhole field of view of " +
                    format_camera_value(fov_deg) + " deg across it; allowed " + format_camera_value(lo) + " .. " +
                    format_camera_value(hi) + " px)");
  }
}

}  // namespace

std::string format_camera_value(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s.precision(10);
  s << value;
  return s.str();
}

void validate_pinhole_intrinsics(const std::string& model, int width, int height, double fx,
                                 double fy, double cx, double cy) {
  if (width <= 0 || width > kMaxImageSide) {
    fail(model, "width must be in 1.." + std::to_string(kMaxImageSide) + ", got " + std::to_string(width));
  }
  if (height <= 0 || height > kMaxImageSide) {
    fail(model, "height must be in 1.." + std::to_string(kMaxImageSide) + ", got " + std::to_string(height));
  }
  require_positive_finite(model, "fx", fx);
  require_positive_finite(model, "fy", fy);
  require_plausible_focal(model, "fx", fx, width, height);
  require_plausible_focal(model, "fy", fy, width, height);
  // Pixels are close to square: an aspect ratio beyond 1:4 is a swapped or mistyped value.
  if (fx > 4.0 * fy || fy > 4.0 * fx) {
    fail(model, "fx = " + format_camera_value(fx) + " and fy = " + format_camera_value(fy) +
                    " differ by more than a factor of 4 (pixels that are not near square)");
  }
  require_principal_point(model, "cx", cx, width, "width");
  require_principal_point(model, "cy", cy, height, "height");
}

void validate_coefficients(const std::string& model, const std::vector<double>& coefficients,
                           const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < coefficients.size(); ++i) {
    if (!std::isfinite(coefficients[i])) {
      const std::string name = i < names.size() ? names[i] : "#" + std::to_string(i);
      fail(model, "distortion coefficient " + name + " is not finite (" +
                      format_camera_value(coefficients[i]) + ")");
    }
  }
}

void validate_max_half_fov(const std::string& model, double max_half_fov, double limit) {
  if (max_half_fov == 0.0) return;
  if (!std::isfinite(max_half_fov) || max_half_fov < 0.0 || max_half_fov > limit) {
    fail(model, "max_half_fov must be 0 (automatic) or in (0, " + format_camera_value(limit) +
                    "] rad, got " + format_camera_value(max_half_fov));
  }
}

}  // namespace geoflow
