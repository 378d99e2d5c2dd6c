# EuRoC MAV (ASL folders, 752x480 at 20 Hz, ADIS16448 at 200 Hz): cam0 and the IMU only
# (monocular-inertial). Usage: geoflow run --dataset V1_01_easy --config configs/euroc_mono_inertial.yaml --out traj.txt
run:
  mode: realtime
dataset:
  format: euroc
  camera_count: 1            # cam0 only
imu:
  use_imu: true              # noise densities from mav0/imu0/sensor.yaml
features:
  max_keypoints_per_camera: 1000   # monocular: more features carry the map (ORB-SLAM3's EuRoC mono setting)
  pyramid_levels: 8
  scale_factor: 1.2
  fast_threshold: 20
  min_fast_threshold: 7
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
