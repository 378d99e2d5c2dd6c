# EuRoC MAV (ASL folders): cam0 + cam1 (11 cm baseline) and the IMU (stereo-inertial); metric
# from the first frame. Usage: geoflow run --dataset MH_01_easy --config configs/euroc_stereo_inertial.yaml --out traj.txt
run:
  mode: realtime
dataset:
  format: euroc
  camera_count: 2
imu:
  use_imu: true
features:
  max_keypoints_per_camera: 500
  pyramid_levels: 8
  scale_factor: 1.2
tracking:
  klt_window: 21
  search_radius_px: 15
mapping:
  keyframe_parallax_px: 10
  keyframe_max_interval_s: 0.5
  local_window_size: 10
loop:
  enabled: true              # the build's default vocabulary unless loop.vocabulary or --vocabulary names one
output:
  trajectory_frame: body
