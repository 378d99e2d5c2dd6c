#include "camera/camera_factory.h"

#include <cmath>
#include <sstream>

#include "camera/intrinsics_validation.h"
#include "camera/kannala_brandt.h"
#include "camera/pinhole_radtan.h"
#include "common/error.h"

namespace geoflow {
namespace {

std::vector<std::string> distortion_names(const std::string& type) {
  if (type == "pinhole-radtan") return {"k1", "k2", "p1", "p2", "k3"};
  if (type == "kannala-brandt") return {"k1", "k2", "k3", "k4"};
  return {};
}

}  // namespace

std::vector<std::string> camera_model_types() { return {"pinhole-radtan", "kannala-brandt"}; }

std::shared_ptr<CameraModel> make_camera_model(const std::string& type, int width, int height,
                                               const std::vector<double>& intrinsics,
                                               const std::vector<double>& distortion) {
  return make_camera_model(type, width, height, intrinsics, distortion, 0.0);
}

std::shared_ptr<CameraModel> make_camera_model(const std::string& type, int width, int height,
                                               const std::vector<double>& intrinsics,
                                               const std::vector<double>& distortion,
                                               double max_half_fov) {
  if (type != "pinhole-radtan" && type != "kannala-brandt") {
    throw Error("unknown camera model type '" + type + "' (expected pinhole-radtan or kannala-brandt)");
  }
  if (intrinsics.size() != 4) {
    throw Error(type + " camera: expected 4 intrinsics (fx fy cx cy), got " +
                std::to_string(intrinsics.size()));
  }
  // The constructors validate each value and name it in their messages.
  if (type == "pinhole-radtan") {
    return std::make_shared<PinholeRadtanCamera>(width, height, intrinsics[0], intrinsics[1],
                                                 intrinsics[2], intrinsics[3], distortion, max_half_fov);
  }
  return std::make_shared<KannalaBrandtCamera>(width, height, intrinsics[0], intrinsics[1],
                                               intrinsics[2], intrinsics[3], distortion, max_half_fov);
}

std::string describe(const CameraModel& model) {
  std::ostringstream s;
  s << model.type_name() << ' ' << model.width() << 'x' << model.height();
  const std::vector<double> intr = model.intrinsics();
  const char* const intr_names[] = {"fx", "fy", "cx", "cy"};
  for (std::size_t i = 0; i < intr.size(); ++i) {
    s << ' ' << (i < 4 ? intr_names[i] : "c" + std::to_string(i)) << '=' << format_camera_value(intr[i]);
  }
  const std::vector<double> dist = model.distortion();
  const std::vector<std::string> names = distortion_names(model.type_name());
  if (dist.empty()) s << " no-distortion";
  for (std::size_t i = 0; i < dist.size(); ++i) {
    s << ' ' << (i < names.size() ? names[i] : "d" + std::to_string(i)) << '='
      << format_camera_value(dist[i]);
  }
  s.precision(2);
  s << " fov=" << std::fixed << 2.0 * model.max_half_fov() * 180.0 / M_PI << "deg";
  return s.str();
}

}  // namespace geoflow
