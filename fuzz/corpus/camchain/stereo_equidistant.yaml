cam0:
  camera_model: pinhole
  distortion_model: equidistant
  distortion_coeffs: [0.01, -0.002, 0.0003, -0.0001]
  intrinsics: [300.0, 300.0, 320.0, 240.0]
  resolution: [640, 480]
cam1:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.1]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_model: equidistant
  distortion_coeffs: [0.01, -0.002, 0.0003, -0.0001]
  intrinsics: [300.0, 300.0, 320.0, 240.0]
  resolution: [640, 480]
