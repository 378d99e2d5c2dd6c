# Hilti SLAM Challenge 2022 (Alphasense: five 720x540 global-shutter cameras at 10 Hz, front
# stereo pair + left, right, up; Bosch BMI085 IMU at 400 Hz), converted to EuRoC ASL folders
# with the challenge's Kalibr camchain beside mav0/. All five cameras and the IMU.
# Usage: geoflow run --dataset exp07_long_corridor --config configs/hilti2022_multicam.yaml --out traj.txt
run:
  mode: realtime
dataset:
  format: euroc
  sync_tolerance_ms: 5       # the Alphasense triggers all cameras together; bags stamp them ~us apart
  camera_count: 0            # all cameras of the camchain
imu:
  use_imu: true
  # BMI085 densities from Hilti's imu.yaml; they override the folder's imu0/sensor.yaml.
  gyroscope_noise_density: 0.00019
  gyroscope_random_walk: 0.0000266
  accelerometer_noise_density: 0.0019
  accelerometer_random_walk: 0.0003
features:
  max_keypoints_per_camera: 500
  pyramid_levels: 8
tracking:
  klt_window: 21
  search_radius_px: 20       # 10 Hz: larger inter-frame motion
mapping:
  keyframe_parallax_px: 10
  keyframe_max_interval_s: 0.5
  local_window_size: 10
loop:
  enabled: true              # the build's default vocabulary unless loop.vocabulary or --vocabulary names one
output:
  trajectory_frame: body
