#include "io/calibration.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "camera/camera_factory.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "geometry/so3.h"
#include "io/yaml_util.h"

namespace geoflow {
namespace {

constexpr double kOrthonormalTolerance = 1e-4;

// Builds the camera model, turning the factory's Error into an InputError that names the file
// and the camera ("calib.yaml:12: cam1: fx must be > 0, got -3").
std::shared_ptr<const CameraModel> make_model_checked(const YamlNode& camera_node,
                                                      const std::string& camera_name,
                                                      const std::string& type, int width,
                                                      int height,
                                                      const std::vector<double>& intrinsics,
                                                      const std::vector<double>& distortion) {
  try {
    return make_camera_model(type, width, height, intrinsics, distortion);
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    throw InputError(camera_node.file(), camera_name + ": " + e.what(), camera_node.line());
  }
}

Eigen::Matrix4d read_transform(const YamlNode& node) {
  return node.as_matrix(4, 4);
}

// The Kalibr / EuRoC names of a model and its distortion.
struct KalibrModelNames {
  std::string camera_model;
  std::string distortion_model;
};

KalibrModelNames kalibr_names(const CameraModel& model, const std::string& camera_name) {
  const std::string type = model.type_name();
  if (type == "pinhole-radtan") {
    return {"pinhole", model.distortion().empty() ? "none" : "radtan"};
  }
  if (type == "kannala-brandt") return {"pinhole", "equidistant"};
  throw Error(camera_name + ": camera model '" + type + "' cannot be written as a Kalibr camera");
}

std::string matrix_rows_yaml(const Eigen::Matrix4d& T, const std::string& indent) {
  std::string text;
  for (int i = 0; i < 4; ++i) {
    text += indent + "- " +
            format_flow_sequence({T(i, 0), T(i, 1), T(i, 2), T(i, 3)}) + "\n";
  }
  return text;
}

// EuRoC's layout: `data: [` then one matrix row per line.
std::string euroc_matrix_yaml(const Eigen::Matrix4d& T) {
  std::string text = "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int i = 0; i < 4; ++i) {
    if (i > 0) text += ",\n         ";
    for (int j = 0; j < 4; ++j) text += (j > 0 ? ", " : "") + format_double_exact(T(i, j));
  }
  return text + "]\n";
}

void write_text_file(const std::string& path, const std::string& text) { write_file_atomically(path, text); }

std::string int_pair(int a, int b) { return "[" + std::to_string(a) + ", " + std::to_string(b) + "]"; }

bool is_camera_key(const std::string& key, int* index) {
  if (key.size() < 4 || key.compare(0, 3, "cam") != 0) return false;
  int value = 0;
  for (std::size_t i = 3; i < key.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(key[i]))) return false;
    if (value > 100000) return false;
    value = value * 10 + (key[i] - '0');
  }
  if (key.size() > 4 && key[3] == '0') return false;  // "cam01" is not a Kalibr name
  *index = value;
  return true;
}

double read_noise_value(const YamlNode& root, const std::string& key) {
  const YamlNode node = root.child(key);
  const double value = node.as_double();
  if (value < 0.0) node.fail("noise density must be >= 0, got " + format_double_exact(value));
  return value;
}

}  // namespace

SE3 se3_from_matrix_checked(const Eigen::Matrix4d& T, const std::string& file,
                            const std::string& key_path, int line) {
  const std::string prefix = key_path.empty() ? "" : key_path + ": ";
  if (!T.allFinite()) throw InputError(file, prefix + "transform has non-finite values", line);
  if (std::abs(T(3, 0)) > 1e-9 || std::abs(T(3, 1)) > 1e-9 || std::abs(T(3, 2)) > 1e-9 ||
      std::abs(T(3, 3) - 1.0) > 1e-9) {
    std::ostringstream row;
    row << T(3, 0) << " " << T(3, 1) << " " << T(3, 2) << " " << T(3, 3);
    throw InputError(file, prefix + "last row of the 4x4 transform must be 0 0 0 1, got " + row.str(),
                     line);
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double orthonormal_error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (orthonormal_error > kOrthonormalTolerance || det < 0.0) {
    std::ostringstream msg;
    msg << prefix << "rotation part is not a rotation matrix (max |R^T R - I| = " << orthonormal_error
        << ", det = " << det << ")";
    throw InputError(file, msg.str(), line);
  }
  return SE3(so3_normalize(R), Eigen::Vector3d(T.topRightCorner<3, 1>()));
}

RigCalibration read_kalibr_rig_calibration(const std::string& path) {
  const YamlNode root = load_yaml_file(path);
  if (!root.is_map()) root.fail("expected a Kalibr camchain with keys cam0, cam1, ...");
  std::map<int, std::string> camera_keys;
  for (const std::string& key : root.keys()) {
    int index = 0;
    if (!is_camera_key(key, &index)) {
      root.child(key).fail("unexpected top-level key (a Kalibr camchain has only cam0..camN-1)");
    }
    camera_keys[index] = key;
  }
  if (camera_keys.empty()) throw InputError(path, "no cameras (expected keys cam0, cam1, ...)");
  const int num_cameras = static_cast<int>(camera_keys.size());
  for (int k = 0; k < num_cameras; ++k) {
    if (!camera_keys.count(k)) {
      throw InputError(path, "cameras must be numbered cam0..cam" + std::to_string(num_cameras - 1) +
                                 " without gaps; cam" + std::to_string(k) + " is missing");
    }
  }

  bool any_imu_extrinsics = false;
  for (int k = 0; k < num_cameras; ++k) {
    any_imu_extrinsics = any_imu_extrinsics || root.child(camera_keys[k]).has("T_cam_imu");
  }
  if (!any_imu_extrinsics) {
    spdlog::warn("{}: no T_cam_imu (camera-only calibration): the body frame is cam0", path);
  }

  RigCalibration calibration;
  std::vector<RigCamera> cameras;
  for (int k = 0; k < num_cameras; ++k) {
    const std::string name = camera_keys[k];
    const YamlNode cam = root.child(name);
    cam.check_keys({"T_cam_imu", "T_cn_cnm1", "cam_overlaps", "camera_model", "distortion_coeffs",
                    "distortion_model", "intrinsics", "resolution", "rostopic",
                    "timeshift_cam_imu"});
    const YamlNode model_node = cam.child("camera_model");
    const std::string camera_model = model_node.as_string();
    if (camera_model != "pinhole") {
      model_node.fail("camera_model '" + camera_model +
                      "' is not supported (supported: pinhole with distortion_model radtan, "
                      "equidistant or none; omni, ds, eucm and others are not implemented)");
    }
    const std::vector<double> intrinsics = cam.child("intrinsics").as_doubles(4);
    const std::vector<int> resolution = cam.child("resolution").as_ints(2);

    std::string distortion_model = "none";
    std::optional<YamlNode> distortion_model_node = cam.optional_child("distortion_model");
    if (distortion_model_node) distortion_model = distortion_model_node->as_string();
    std::vector<double> coeffs;
    if (std::optional<YamlNode> c = cam.optional_child("distortion_coeffs")) coeffs = c->as_doubles();

    std::string type;
    if (distortion_model == "radtan") {
      type = "pinhole-radtan";
    } else if (distortion_model == "equidistant") {
      type = "kannala-brandt";
    } else if (distortion_model == "none") {
      type = "pinhole-radtan";
      for (double c : coeffs) {
        if (c != 0.0) cam.child("distortion_coeffs").fail("distortion_model none with non-zero coefficients");
      }
      coeffs.clear();
    } else {
      (distortion_model_node ? *distortion_model_node : cam)
          .fail("distortion_model '" + distortion_model +
                "' is not supported (supported: radtan, equidistant, none)");
    }

    RigCamera camera;
    camera.name = name;
    camera.model = make_model_checked(cam, name, type, resolution[0], resolution[1], intrinsics, coeffs);

    if (std::optional<YamlNode> t = cam.optional_child("T_cam_imu")) {
      const SE3 T_c_b = se3_from_matrix_checked(read_transform(*t), path, t->key_path(), t->line());
      camera.T_b_c = T_c_b.inverse();
    } else if (!any_imu_extrinsics) {
      if (k == 0) {
        camera.T_b_c = SE3::identity();
      } else {
        const YamlNode t = cam.child("T_cn_cnm1");
        const SE3 T_cn_cnm1 = se3_from_matrix_checked(read_transform(t), path, t.key_path(), t.line());
        camera.T_b_c = cameras.back().T_b_c * T_cn_cnm1.inverse();
      }
    } else {
      cam.fail("missing key 'T_cam_imu' (other cameras of this file have one)");
    }

    int64_t shift_ns = 0;
    if (std::optional<YamlNode> s = cam.optional_child("timeshift_cam_imu")) {
      const double seconds = s->as_double();
      if (std::abs(seconds) > 1e3) s->fail("time shift of more than 1000 s is not plausible");
      shift_ns = std::llround(seconds * 1e9);
    }
    std::string rostopic;
    if (std::optional<YamlNode> r = cam.optional_child("rostopic")) rostopic = r->as_string();

    cameras.push_back(camera);
    calibration.timeshift_cam_imu_ns.push_back(shift_ns);
    calibration.rostopics.push_back(rostopic);
  }
  calibration.rig = Rig(cameras);
  return calibration;
}

Rig read_kalibr_camchain(const std::string& path) { return read_kalibr_rig_calibration(path).rig; }

void write_kalibr_camchain(const std::string& path, const RigCalibration& calibration) {
  const Rig& rig = calibration.rig;
  std::string text = "# Kalibr camchain-imucam, written by geoflow. T_cam_imu = T_c_b.\n";
  for (std::size_t k = 0; k < rig.size(); ++k) {
    const RigCamera& camera = rig.camera(k);
    const std::string key = "cam" + std::to_string(k);
    if (!camera.model) throw Error(key + ": camera has no model");
    const KalibrModelNames names = kalibr_names(*camera.model, key);
    const std::vector<double> all = camera.model->intrinsics();
    if (all.size() < 4) throw Error(key + ": camera model has fewer than 4 intrinsics");
    text += key + ":\n";
    text += "  T_cam_imu:\n" + matrix_rows_yaml(camera.T_b_c.inverse().matrix(), "  ");
    if (k > 0) {
      const SE3 T_cn_cnm1 = camera.T_b_c.inverse() * rig.camera(k - 1).T_b_c;
      text += "  T_cn_cnm1:\n" + matrix_rows_yaml(T_cn_cnm1.matrix(), "  ");
    }
    text += "  camera_model: " + names.camera_model + "\n";
    text += "  distortion_coeffs: " + format_flow_sequence(camera.model->distortion()) + "\n";
    text += "  distortion_model: " + names.distortion_model + "\n";
    text += "  intrinsics: " + format_flow_sequence({all[0], all[1], all[2], all[3]}) + "\n";
    text += "  resolution: " + int_pair(camera.model->width(), camera.model->height()) + "\n";
    if (k < calibration.rostopics.size() && !calibration.rostopics[k].empty()) {
      text += "  rostopic: " + yaml_quote(calibration.rostopics[k]) + "\n";
    }
    const int64_t shift_ns = k < calibration.timeshift_cam_imu_ns.size() ? calibration.timeshift_cam_imu_ns[k] : 0;
    text += "  timeshift_cam_imu: " + format_double_exact(static_cast<double>(shift_ns) * 1e-9) + "\n";
  }
  write_text_file(path, text);
}

void write_kalibr_camchain(const std::string& path, const Rig& rig) {
  RigCalibration calibration;
  calibration.rig = rig;
  write_kalibr_camchain(path, calibration);
}

EurocCameraSensor read_euroc_camera_sensor(const std::string& path, const std::string& name) {
  const YamlNode root = load_yaml_file(path);
  if (std::optional<YamlNode> s = root.optional_child("sensor_type")) {
    if (s->as_string() != "camera") s->fail("expected sensor_type camera, got '" + s->as_string() + "'");
  }
  const YamlNode model_node = root.child("camera_model");
  const std::string camera_model = model_node.as_string();
  if (camera_model != "pinhole") {
    model_node.fail("camera_model '" + camera_model +
                    "' is not supported (supported: pinhole with radial-tangential or equidistant "
                    "distortion)");
  }
  const std::vector<double> intrinsics = root.child("intrinsics").as_doubles(4);
  const std::vector<int> resolution = root.child("resolution").as_ints(2);
  std::vector<double> coeffs;
  if (std::optional<YamlNode> c = root.optional_child("distortion_coefficients")) coeffs = c->as_doubles();
  std::string distortion_model = "radial-tangential";
  std::optional<YamlNode> dm = root.optional_child("distortion_model");
  if (dm) distortion_model = dm->as_string();
  std::string type;
  if (distortion_model == "radial-tangential" || distortion_model == "radtan" ||
      distortion_model == "plumb_bob") {
    type = "pinhole-radtan";
  } else if (distortion_model == "equidistant" || distortion_model == "fisheye" ||
             distortion_model == "kannala-brandt") {
    type = "kannala-brandt";
  } else if (distortion_model == "none") {
    type = "pinhole-radtan";
    coeffs.clear();
  } else {
    dm->fail("distortion_model '" + distortion_model +
             "' is not supported (supported: radial-tangential, equidistant, none)");
  }

  EurocCameraSensor sensor;
  sensor.camera.name = name;
  sensor.camera.model = make_model_checked(root, name, type, resolution[0], resolution[1], intrinsics, coeffs);
  const YamlNode t = root.child("T_BS");
  sensor.camera.T_b_c = se3_from_matrix_checked(read_transform(t), path, t.key_path(), t.line());
  if (std::optional<YamlNode> r = root.optional_child("rate_hz")) {
    sensor.rate_hz = r->as_double();
    if (sensor.rate_hz <= 0.0) r->fail("rate must be > 0, got " + format_double_exact(sensor.rate_hz));
  }
  return sensor;
}

RigCamera read_euroc_camera_yaml(const std::string& path, const std::string& name) {
  return read_euroc_camera_sensor(path, name).camera;
}

void write_euroc_camera_yaml(const std::string& path, const RigCamera& camera, double rate_hz) {
  if (!camera.model) throw Error(path + ": camera " + camera.name + " has no model");
  const KalibrModelNames names = kalibr_names(*camera.model, camera.name);
  const std::vector<double> all = camera.model->intrinsics();
  if (all.size() < 4) throw Error(path + ": camera model has fewer than 4 intrinsics");
  std::string text = "%YAML:1.0\n";
  text += "# EuRoC camera sensor definition, written by geoflow. T_BS = T_b_c.\n";
  text += "sensor_type: camera\n";
  text += "comment: " + yaml_quote(camera.name.empty() ? "camera" : camera.name) + "\n";
  text += euroc_matrix_yaml(camera.T_b_c.matrix());
  text += "rate_hz: " + format_double_exact(rate_hz) + "\n";
  text += "resolution: " + int_pair(camera.model->width(), camera.model->height()) + "\n";
  text += "camera_model: pinhole\n";
  text += "intrinsics: " + format_flow_sequence({all[0], all[1], all[2], all[3]}) + "\n";
  text += std::string("distortion_model: ") +
          (names.distortion_model == "equidistant" ? "equidistant" : "radial-tangential") + "\n";
  text += "distortion_coefficients: " + format_flow_sequence(camera.model->distortion()) + "\n";
  write_text_file(path, text);
}

ImuSensor read_imu_sensor_yaml(const std::string& path) {
  const YamlNode file_root = load_yaml_file(path);
  YamlNode root = file_root;
  // Kalibr's imu result files nest everything under imu0.
  if (!root.has("gyroscope_noise_density") && root.has("imu0")) root = root.child("imu0");
  if (std::optional<YamlNode> s = root.optional_child("sensor_type")) {
    if (s->as_string() != "imu") s->fail("expected sensor_type imu, got '" + s->as_string() + "'");
  }
  ImuSensor sensor;
  sensor.noise.gyroscope_noise_density = read_noise_value(root, "gyroscope_noise_density");
  sensor.noise.gyroscope_random_walk = read_noise_value(root, "gyroscope_random_walk");
  sensor.noise.accelerometer_noise_density = read_noise_value(root, "accelerometer_noise_density");
  sensor.noise.accelerometer_random_walk = read_noise_value(root, "accelerometer_random_walk");

  std::optional<YamlNode> update_rate = root.optional_child("update_rate");
  std::optional<YamlNode> rate_hz = root.optional_child("rate_hz");
  if (!update_rate && !rate_hz) {
    throw InputError(path, "missing key 'update_rate' (Kalibr) or 'rate_hz' (EuRoC)", root.line());
  }
  const YamlNode& rate_node = update_rate ? *update_rate : *rate_hz;
  sensor.noise.rate_hz = rate_node.as_double();
  if (sensor.noise.rate_hz <= 0.0) {
    rate_node.fail("IMU rate must be > 0, got " + format_double_exact(sensor.noise.rate_hz));
  }
  if (update_rate && rate_hz && rate_hz->as_double() != sensor.noise.rate_hz) {
    rate_hz->fail("rate_hz " + format_double_exact(rate_hz->as_double()) +
                  " disagrees with update_rate " + format_double_exact(sensor.noise.rate_hz));
  }
  if (std::optional<YamlNode> t = root.optional_child("T_BS")) {
    sensor.T_B_S = se3_from_matrix_checked(read_transform(*t), path, t->key_path(), t->line());
  }
  return sensor;
}

ImuNoise read_imu_yaml(const std::string& path) { return read_imu_sensor_yaml(path).noise; }

void write_euroc_imu_yaml(const std::string& path, const ImuNoise& noise) {
  std::string text = "%YAML:1.0\n";
  text += "# EuRoC IMU sensor definition, written by geoflow (Kalibr noise names and units).\n";
  text += "sensor_type: imu\n";
  text += "comment: geoflow IMU\n";
  text += euroc_matrix_yaml(Eigen::Matrix4d::Identity());
  text += "rate_hz: " + format_double_exact(noise.rate_hz) + "\n";
  text += "gyroscope_noise_density: " + format_double_exact(noise.gyroscope_noise_density) +
          "     # [ rad / s / sqrt(Hz) ]\n";
  text += "gyroscope_random_walk: " + format_double_exact(noise.gyroscope_random_walk) +
          "       # [ rad / s^2 / sqrt(Hz) ]\n";
  text += "accelerometer_noise_density: " + format_double_exact(noise.accelerometer_noise_density) +
          "  # [ m / s^2 / sqrt(Hz) ]\n";
  text += "accelerometer_random_walk: " + format_double_exact(noise.accelerometer_random_walk) +
          "    # [ m / s^3 / sqrt(Hz) ]\n";
  write_text_file(path, text);
}

}  // namespace geoflow
