#include "io/calibration.h"

#include <gtest/gtest.h>

#include "camera/camera_factory.h"
#include "io/io_test_util.h"

namespace geoflow {
namespace {

using test::expect_input_error;
using test::TempDir;
using test::write_file;

std::string what(const InputError& e) { return e.what(); }

void expect_same_camera(const RigCamera& a, const RigCamera& b, double tol) {
  ASSERT_TRUE(a.model && b.model);
  EXPECT_EQ(a.model->type_name(), b.model->type_name());
  EXPECT_EQ(a.model->width(), b.model->width());
  EXPECT_EQ(a.model->height(), b.model->height());
  const std::vector<double> ia = a.model->intrinsics(), ib = b.model->intrinsics();
  ASSERT_EQ(ia.size(), ib.size());
  for (std::size_t i = 0; i < ia.size(); ++i) EXPECT_NEAR(ia[i], ib[i], tol) << a.name << " intrinsic " << i;
  const std::vector<double> da = a.model->distortion(), db = b.model->distortion();
  ASSERT_EQ(da.size(), db.size()) << a.name;
  for (std::size_t i = 0; i < da.size(); ++i) EXPECT_NEAR(da[i], db[i], tol) << a.name << " distortion " << i;
  EXPECT_LE((a.T_b_c.matrix() - b.T_b_c.matrix()).cwiseAbs().maxCoeff(), tol) << a.name;
}

// A Kalibr camchain-imucam as Kalibr writes it (two cameras, the second a fisheye).
const char* kKalibrTwoCameras = R"(cam0:
  T_cam_imu:
  - [0.0, -1.0, 0.0, 1.0]
  - [1.0, 0.0, 0.0, 2.0]
  - [0.0, 0.0, 1.0, 3.0]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
  timeshift_cam_imu: 0.0015
cam1:
  T_cam_imu:
  - [1.0, 0.0, 0.0, -0.11]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  T_cn_cnm1:
  - [0.0, 1.0, 0.0, 0.0]
  - [-1.0, 0.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [0.01, -0.002, 0.0003, -0.00004]
  distortion_model: equidistant
  intrinsics: [190.9, 190.8, 254.9, 256.9]
  resolution: [512, 512]
  rostopic: /cam1/image_raw
)";

TEST(KalibrCamchain, ReadsKalibrFileAndInvertsTCamImu) {
  TempDir dir;
  const std::string path = dir.file("camchain-imucam.yaml");
  write_file(path, kKalibrTwoCameras);
  const RigCalibration calib = read_kalibr_rig_calibration(path);
  ASSERT_EQ(calib.rig.size(), 2u);
  const RigCamera& cam0 = calib.rig.camera(0);
  EXPECT_EQ(cam0.name, "cam0");
  EXPECT_EQ(cam0.model->type_name(), "pinhole-radtan");
  EXPECT_EQ(cam0.model->width(), 752);
  EXPECT_EQ(cam0.model->height(), 480);
  EXPECT_EQ(cam0.model->intrinsics(), (std::vector<double>{458.654, 457.296, 367.215, 248.375}));
  EXPECT_EQ(cam0.model->distortion(), (std::vector<double>{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}));
  // T_cam_imu = [Rz(90) | (1,2,3)]  =>  T_b_c maps the camera origin to -R^T t = (-2, 1, -3).
  EXPECT_LT((cam0.T_b_c.translation() - Eigen::Vector3d(-2, 1, -3)).norm(), 1e-15);
  EXPECT_LT((cam0.T_b_c * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(-2, 0, -3)).norm(), 1e-15);
  const RigCamera& cam1 = calib.rig.camera(1);
  EXPECT_EQ(cam1.model->type_name(), "kannala-brandt");
  EXPECT_EQ(cam1.model->distortion(), (std::vector<double>{0.01, -0.002, 0.0003, -0.00004}));
  EXPECT_LT((cam1.T_b_c.translation() - Eigen::Vector3d(0.11, 0, 0)).norm(), 1e-15);
  ASSERT_EQ(calib.timeshift_cam_imu_ns.size(), 2u);
  EXPECT_EQ(calib.timeshift_cam_imu_ns[0], 1'500'000);
  EXPECT_EQ(calib.timeshift_cam_imu_ns[1], 0);
  EXPECT_EQ(calib.rostopics[1], "/cam1/image_raw");
  // The Rig-only entry point gives the same rig.
  const Rig rig = read_kalibr_camchain(path);
  expect_same_camera(rig.camera(1), cam1, 0.0);
}

TEST(KalibrCamchain, RoundTripOneToFiveCamerasMixingModels) {
  TempDir dir;
  for (int n = 1; n <= 5; ++n) {
    RigCalibration calib;
    calib.rig = test::make_test_rig(n, 640, 480, /*mix=*/true);
    for (int k = 0; k < n; ++k) {
      calib.timeshift_cam_imu_ns.push_back(-1'234'567 * k + 89);
      calib.rostopics.push_back(k == 2 ? "" : "/rig/cam" + std::to_string(k) + "/image raw");
    }
    const std::string path = dir.file("camchain" + std::to_string(n) + ".yaml");
    write_kalibr_camchain(path, calib);
    const RigCalibration back = read_kalibr_rig_calibration(path);
    ASSERT_EQ(back.rig.size(), static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      SCOPED_TRACE("cameras " + std::to_string(n) + ", cam" + std::to_string(k));
      expect_same_camera(back.rig.camera(static_cast<std::size_t>(k)), calib.rig.camera(static_cast<std::size_t>(k)), 1e-12);
      EXPECT_EQ(back.rig.camera(static_cast<std::size_t>(k)).name, "cam" + std::to_string(k));
      EXPECT_EQ(back.timeshift_cam_imu_ns[static_cast<std::size_t>(k)], calib.timeshift_cam_imu_ns[static_cast<std::size_t>(k)]);
      EXPECT_EQ(back.rostopics[static_cast<std::size_t>(k)], calib.rostopics[static_cast<std::size_t>(k)]);
    }
    if (n >= 2) {
      EXPECT_EQ(back.rig.camera(1).model->type_name(), "kannala-brandt");
      EXPECT_EQ(back.rig.camera(0).model->type_name(), "pinhole-radtan");
    }
  }
}

TEST(KalibrCamchain, RigOverloadAndUndistortedPinholeRoundTrip) {
  TempDir dir;
  Rig rig;
  RigCamera camera;
  camera.name = "cam0";
  camera.model = make_camera_model("pinhole-radtan", 640, 480, {525.0, 525.0, 319.5, 239.5}, {});
  camera.T_b_c = SE3(so3_exp(Eigen::Vector3d(0.1, 0.2, 0.3)), Eigen::Vector3d(0.01, 0.02, 0.03));
  rig.add_camera(camera);
  const std::string path = dir.file("pinhole.yaml");
  write_kalibr_camchain(path, rig);
  EXPECT_NE(test::read_file(path).find("distortion_model: none"), std::string::npos);
  const Rig back = read_kalibr_camchain(path);
  expect_same_camera(back.camera(0), camera, 1e-12);
  EXPECT_TRUE(back.camera(0).model->distortion().empty());
}

TEST(KalibrCamchain, CameraOnlyCalibrationPutsBodyAtCam0) {
  TempDir dir;
  const std::string path = dir.file("camchain.yaml");
  write_file(path, R"(cam0:
  camera_model: pinhole
  distortion_model: radtan
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  intrinsics: [400.0, 400.0, 320.0, 240.0]
  resolution: [640, 480]
cam1:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.1]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_model: radtan
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  intrinsics: [400.0, 400.0, 320.0, 240.0]
  resolution: [640, 480]
)");
  const Rig rig = read_kalibr_camchain(path);
  ASSERT_EQ(rig.size(), 2u);
  EXPECT_LT(rig.T_b_c(0).log().norm(), 1e-15);
  // p_c1 = p_c0 - (0.1, 0, 0): the right camera sits at x = +0.1 in the body (cam0) frame.
  EXPECT_LT((rig.T_b_c(1).translation() - Eigen::Vector3d(0.1, 0, 0)).norm(), 1e-15);
}

// Writes `text` as a camchain and returns the error reading it raises.
InputError camchain_error(const TempDir& dir, const std::string& text) {
  const std::string path = dir.file("calib.yaml");
  write_file(path, text);
  InputError e = expect_input_error([&] { read_kalibr_camchain(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_NE(what(e).find(path), std::string::npos) << what(e);
  return e;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

TEST(KalibrCamchainErrors, MissingFile) {
  const InputError e = expect_input_error([] { read_kalibr_camchain("/no/such/camchain.yaml"); });
  EXPECT_EQ(e.file(), "/no/such/camchain.yaml");
  EXPECT_NE(what(e).find("not found"), std::string::npos);
}

TEST(KalibrCamchainErrors, MalformedYaml) {
  TempDir dir;
  const InputError e = camchain_error(dir, replace(kKalibrTwoCameras, "resolution: [752, 480]", "resolution: [752, 480"));
  EXPECT_NE(what(e).find("malformed YAML"), std::string::npos) << what(e);
  EXPECT_GT(e.line(), 0);
}

TEST(KalibrCamchainErrors, MissingKey) {
  TempDir dir;
  const InputError e = camchain_error(dir, replace(kKalibrTwoCameras, "  intrinsics: [190.9, 190.8, 254.9, 256.9]\n", ""));
  EXPECT_NE(what(e).find("missing key 'cam1.intrinsics'"), std::string::npos) << what(e);
}

TEST(KalibrCamchainErrors, NanIntrinsics) {
  TempDir dir;
  const InputError e = camchain_error(dir, replace(kKalibrTwoCameras, "[458.654, 457.296", "[458.654, .nan"));
  EXPECT_NE(what(e).find("cam0.intrinsics[1]: value is NaN"), std::string::npos) << what(e);
  EXPECT_EQ(e.line(), 11);
}

TEST(KalibrCamchainErrors, NegativeFocalLengthNamesTheCamera) {
  TempDir dir;
  const InputError e = camchain_error(dir, replace(kKalibrTwoCameras, "[190.9, 190.8", "[-3.0, 190.8"));
  EXPECT_NE(what(e).find("cam1: "), std::string::npos) << what(e);
  EXPECT_NE(what(e).find("fx"), std::string::npos) << what(e);
  EXPECT_NE(what(e).find("-3"), std::string::npos) << what(e);
}

TEST(KalibrCamchainErrors, WrongDistortionCountNamesTheCamera) {
  TempDir dir;
  const InputError e = camchain_error(dir, replace(kKalibrTwoCameras, "[0.01, -0.002, 0.0003, -0.00004]", "[0.01, -0.002]"));
  EXPECT_NE(what(e).find("cam1: "), std::string::npos) << what(e);
}

TEST(KalibrCamchainErrors, UnsupportedCameraModels) {
  TempDir dir;
  for (const std::string model : {"omni", "ds", "eucm"}) {
    const InputError e = camchain_error(dir, replace(kKalibrTwoCameras, "camera_model: pinhole\n  distortion_coeffs: [0.01",
                                                     "camera_model: " + model + "\n  distortion_coeffs: [0.01"));
    EXPECT_NE(what(e).find("cam1.camera_model: camera_model '" + model + "' is not supported"), std::string::npos)
        << what(e);
  }
  const InputError fov = camchain_error(dir, replace(kKalibrTwoCameras, "distortion_model: equidistant", "distortion_model: fov"));
  EXPECT_NE(what(fov).find("distortion_model 'fov' is not supported"), std::string::npos) << what(fov);
}

TEST(KalibrCamchainErrors, NonOrthonormalRotation) {
  TempDir dir;
  const InputError e = camchain_error(dir, replace(kKalibrTwoCameras, "- [1.0, 0.0, 0.0, -0.11]", "- [1.1, 0.0, 0.0, -0.11]"));
  EXPECT_NE(what(e).find("cam1.T_cam_imu: rotation part is not a rotation matrix"), std::string::npos) << what(e);
  const InputError mirror = camchain_error(dir, replace(kKalibrTwoCameras, "- [0.0, 0.0, 1.0, 3.0]", "- [0.0, 0.0, -1.0, 3.0]"));
  EXPECT_NE(what(mirror).find("det = -1"), std::string::npos) << what(mirror);
  const InputError row = camchain_error(dir, replace(kKalibrTwoCameras, "  - [0.0, 0.0, 0.0, 1.0]\n  cam_overlaps: [1]",
                                                     "  - [0.0, 0.0, 0.5, 1.0]\n  cam_overlaps: [1]"));
  EXPECT_NE(what(row).find("last row"), std::string::npos) << what(row);
}

TEST(KalibrCamchainErrors, StructureProblems) {
  TempDir dir;
  const InputError gap = camchain_error(dir, replace(kKalibrTwoCameras, "cam1:\n", "cam2:\n"));
  EXPECT_NE(what(gap).find("cam1 is missing"), std::string::npos) << what(gap);
  const InputError typo = camchain_error(dir, replace(kKalibrTwoCameras, "  resolution: [512, 512]", "  resolutoin: [512, 512]"));
  EXPECT_NE(what(typo).find("unknown key 'cam1.resolutoin'"), std::string::npos) << what(typo);
  const InputError res = camchain_error(dir, replace(kKalibrTwoCameras, "[752, 480]", "[752]"));
  EXPECT_NE(what(res).find("cam0.resolution: expected 2 values, got 1"), std::string::npos) << what(res);
  const InputError other = camchain_error(dir, std::string(kKalibrTwoCameras) + "imu0: {}\n");
  EXPECT_NE(what(other).find("imu0"), std::string::npos) << what(other);
  const InputError half = camchain_error(dir, replace(kKalibrTwoCameras, "cam1:\n  T_cam_imu:\n  - [1.0, 0.0, 0.0, -0.11]\n  - [0.0, 1.0, 0.0, 0.0]\n  - [0.0, 0.0, 1.0, 0.0]\n  - [0.0, 0.0, 0.0, 1.0]\n", "cam1:\n"));
  EXPECT_NE(what(half).find("T_cam_imu"), std::string::npos) << what(half);
}

TEST(EurocCameraYaml, RoundTripBothModels) {
  TempDir dir;
  for (int k = 0; k < 2; ++k) {
    const RigCamera camera = test::make_test_camera(k, 752, 480, /*mix=*/true);
    const std::string path = dir.file("sensor" + std::to_string(k) + ".yaml");
    write_euroc_camera_yaml(path, camera, 20.0);
    const std::string text = test::read_file(path);
    EXPECT_EQ(text.rfind("%YAML:1.0\n", 0), 0u);
    EXPECT_NE(text.find(k == 0 ? "radial-tangential" : "equidistant"), std::string::npos);
    const EurocCameraSensor back = read_euroc_camera_sensor(path, camera.name);
    expect_same_camera(back.camera, camera, 1e-12);
    EXPECT_EQ(back.camera.name, camera.name);
    EXPECT_EQ(back.rate_hz, 20.0);
    expect_same_camera(read_euroc_camera_yaml(path, camera.name), camera, 1e-12);
  }
}

TEST(EurocCameraYaml, ReadsThePublishedCam0File) {
  const std::string path = GEOFLOW_SHARED_DIR "/data/euroc_v101_micro/mav0/cam0/sensor.yaml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real EuRoC data not found at " << path;
  const EurocCameraSensor sensor = read_euroc_camera_sensor(path, "cam0");
  EXPECT_EQ(sensor.camera.model->type_name(), "pinhole-radtan");
  EXPECT_EQ(sensor.camera.model->intrinsics(), (std::vector<double>{458.654, 457.296, 367.215, 248.375}));
  EXPECT_EQ(sensor.camera.model->distortion(), (std::vector<double>{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}));
  EXPECT_EQ(sensor.rate_hz, 20.0);
  EXPECT_NEAR(sensor.camera.T_b_c.translation().x(), -0.0216401454975, 1e-12);
  EXPECT_NEAR(sensor.camera.T_b_c.translation().y(), -0.064676986768, 1e-12);
  EXPECT_NEAR(sensor.camera.T_b_c.rotation()(0, 1), -0.999880929698, 1e-6);
}

TEST(EurocCameraYaml, Errors) {
  TempDir dir;
  const std::string path = dir.file("sensor.yaml");
  const std::string good =
      "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,\n"
      "         0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\nresolution: [752, 480]\n"
      "camera_model: pinhole\nintrinsics: [458.654, 457.296, 367.215, 248.375]\n"
      "distortion_model: radial-tangential\ndistortion_coefficients: [-0.28, 0.07, 0.0002, 1.8e-05]\n";
  write_file(path, good);
  EXPECT_NO_THROW(read_euroc_camera_yaml(path, "cam0"));
  write_file(path, replace(good, "cols: 4", "cols: 3"));
  EXPECT_NE(what(expect_input_error([&] { read_euroc_camera_yaml(path, "cam0"); })).find("T_BS"), std::string::npos);
  write_file(path, replace(good, "distortion_model: radial-tangential", "distortion_model: fov"));
  EXPECT_NE(what(expect_input_error([&] { read_euroc_camera_yaml(path, "cam0"); })).find("'fov' is not supported"),
            std::string::npos);
  write_file(path, replace(good, "[458.654,", "[-1.0,"));
  const InputError fx = expect_input_error([&] { read_euroc_camera_yaml(path, "cam3"); });
  EXPECT_NE(what(fx).find(path), std::string::npos);
  EXPECT_NE(what(fx).find("cam3: "), std::string::npos) << what(fx);
  write_file(path, replace(good, "sensor_type: camera", "sensor_type: imu"));
  EXPECT_NE(what(expect_input_error([&] { read_euroc_camera_yaml(path, "cam0"); })).find("sensor_type"), std::string::npos);
}

TEST(ImuYaml, KalibrEurocAndNestedForms) {
  TempDir dir;
  const std::string kalibr = dir.file("imu.yaml");
  write_file(kalibr,
             "#Accelerometers\naccelerometer_noise_density: 1.86e-03\naccelerometer_random_walk: 4.33e-04\n"
             "gyroscope_noise_density: 1.87e-04\ngyroscope_random_walk: 2.66e-05\nrostopic: /imu0\nupdate_rate: 400.0\n");
  const ImuNoise n = read_imu_yaml(kalibr);
  EXPECT_EQ(n.accelerometer_noise_density, 1.86e-03);
  EXPECT_EQ(n.accelerometer_random_walk, 4.33e-04);
  EXPECT_EQ(n.gyroscope_noise_density, 1.87e-04);
  EXPECT_EQ(n.gyroscope_random_walk, 2.66e-05);
  EXPECT_EQ(n.rate_hz, 400.0);

  const std::string nested = dir.file("imu-result.yaml");
  write_file(nested,
             "imu0:\n  T_i_b: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
             "  accelerometer_noise_density: 0.01\n  accelerometer_random_walk: 0.0002\n"
             "  gyroscope_noise_density: 0.005\n  gyroscope_random_walk: 4.0e-06\n  model: calibrated\n"
             "  rostopic: /imu0\n  time_offset: 0.0\n  update_rate: 200.0\n");
  EXPECT_EQ(read_imu_yaml(nested).gyroscope_noise_density, 0.005);

  const std::string real = GEOFLOW_SHARED_DIR "/data/euroc_v101_micro/mav0/imu0/sensor.yaml";
  if (std::filesystem::exists(real)) {
    const ImuSensor s = read_imu_sensor_yaml(real);
    EXPECT_EQ(s.noise.rate_hz, 200.0);
    EXPECT_EQ(s.noise.gyroscope_noise_density, 1.6968e-04);
    EXPECT_EQ(s.noise.gyroscope_random_walk, 1.9393e-05);
    EXPECT_EQ(s.noise.accelerometer_noise_density, 2.0e-3);
    EXPECT_EQ(s.noise.accelerometer_random_walk, 3.0e-3);
    EXPECT_LT(s.T_B_S.log().norm(), 1e-15);
  }
}

TEST(ImuYaml, WriteReadRoundTripIsExact) {
  TempDir dir;
  ImuNoise noise;
  noise.gyroscope_noise_density = 1.0 / 3.0 * 1e-4;
  noise.gyroscope_random_walk = 2.0 / 7.0 * 1e-5;
  noise.accelerometer_noise_density = 0.1 + 0.2;
  noise.accelerometer_random_walk = 3e-3;
  noise.rate_hz = 333.25;
  const std::string path = dir.file("imu0.yaml");
  write_euroc_imu_yaml(path, noise);
  const ImuSensor back = read_imu_sensor_yaml(path);
  EXPECT_EQ(back.noise.gyroscope_noise_density, noise.gyroscope_noise_density);
  EXPECT_EQ(back.noise.gyroscope_random_walk, noise.gyroscope_random_walk);
  EXPECT_EQ(back.noise.accelerometer_noise_density, noise.accelerometer_noise_density);
  EXPECT_EQ(back.noise.accelerometer_random_walk, noise.accelerometer_random_walk);
  EXPECT_EQ(back.noise.rate_hz, noise.rate_hz);
  EXPECT_LT(back.T_B_S.log().norm(), 1e-15);
}

TEST(ImuYaml, BadValues) {
  TempDir dir;
  const std::string path = dir.file("imu.yaml");
  const std::string good =
      "gyroscope_noise_density: 1.6968e-04\ngyroscope_random_walk: 1.9393e-05\n"
      "accelerometer_noise_density: 2.0000e-3\naccelerometer_random_walk: 3.0000e-3\nupdate_rate: 200.0\n";
  write_file(path, replace(good, "random_walk: 1.9393e-05", "random_walk: -1.9393e-05"));
  InputError e = expect_input_error([&] { read_imu_yaml(path); });
  EXPECT_NE(what(e).find(path), std::string::npos);
  EXPECT_NE(what(e).find("gyroscope_random_walk: noise density must be >= 0"), std::string::npos) << what(e);
  EXPECT_EQ(e.line(), 2);
  write_file(path, replace(good, "2.0000e-3", ".nan"));
  e = expect_input_error([&] { read_imu_yaml(path); });
  EXPECT_NE(what(e).find("accelerometer_noise_density: value is NaN"), std::string::npos) << what(e);
  write_file(path, replace(good, "update_rate: 200.0\n", ""));
  e = expect_input_error([&] { read_imu_yaml(path); });
  EXPECT_NE(what(e).find("update_rate"), std::string::npos) << what(e);
  write_file(path, good + "rate_hz: 100\n");
  e = expect_input_error([&] { read_imu_yaml(path); });
  EXPECT_NE(what(e).find("disagrees"), std::string::npos) << what(e);
  write_file(path, replace(good, "update_rate: 200.0", "update_rate: 0"));
  e = expect_input_error([&] { read_imu_yaml(path); });
  EXPECT_NE(what(e).find("IMU rate must be > 0"), std::string::npos) << what(e);
  write_file(path, replace(good, "gyroscope_noise_density: 1.6968e-04\n", ""));
  e = expect_input_error([&] { read_imu_yaml(path); });
  EXPECT_NE(what(e).find("missing key 'gyroscope_noise_density'"), std::string::npos) << what(e);
}

}  // namespace
}  // namespace geoflow
