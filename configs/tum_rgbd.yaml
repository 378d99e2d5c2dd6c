# TUM RGB-D (rgb.txt / depth.txt, 640x480 Kinect at 30 Hz, depth 5000 per metre): RGB-D without
# an IMU (the accelerometer.txt has no gyroscope beside it). Intrinsics from camchain.yaml beside
# the lists, else from the folder name (fr1/fr2/fr3).
# Usage: geoflow run --dataset rgbd_dataset_freiburg1_xyz --config configs/tum_rgbd.yaml --out traj.txt
run:
  mode: realtime
dataset:
  format: tum
  depth_tolerance_ms: 20     # associate.py's window
imu:
  use_imu: false
features:
  max_keypoints_per_camera: 1000
  pyramid_levels: 8
tracking:
  klt_window: 21
  search_radius_px: 15
mapping:
  keyframe_parallax_px: 10
  keyframe_max_interval_s: 0.5
depth:
  use_depth: true
  depth_scale: 5000
  min_depth_m: 0.3
  max_depth_m: 4.0           # Kinect depth degrades quickly beyond ~4 m
loop:
  enabled: true              # the build's default vocabulary unless loop.vocabulary or --vocabulary names one
output:
  trajectory_frame: camera   # TUM ground truth is the RGB camera's pose
  trajectory_camera: 0
