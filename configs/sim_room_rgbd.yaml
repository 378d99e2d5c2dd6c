# Simulator preset room-rgbd (geoflow simulate --preset room-rgbd --out DIR): 640x480 pinhole with noisy depth + IMU (EuRoC layout), RGB-D-inertial.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Usage: geoflow run --dataset DIR --config configs/sim_room_rgbd.yaml --out traj.txt
run:
  mode: realtime
dataset:
  format: euroc
imu:
  use_imu: true
mapping:
  keyframe_max_interval_s: 0.5
  local_window_size: 10
depth:
  use_depth: true
  depth_scale: 5000
  min_depth_m: 0.2
  max_depth_m: 8.0
loop:
  enabled: true              # the build's default vocabulary unless loop.vocabulary or --vocabulary names one
