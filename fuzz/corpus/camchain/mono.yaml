cam0:
  T_cam_imu:
  - [0.0, -1.0, 0.0, 0.01]
  - [1.0, 0.0, 0.0, -0.06]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_coeffs: [-0.25, 0.06, 0.0001, -0.0001]
  distortion_model: radtan
  intrinsics: [450.0, 449.0, 370.0, 240.0]
  resolution: [752, 480]
  timeshift_cam_imu: 0.001
