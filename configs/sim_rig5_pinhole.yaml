# Simulator preset rig5-pinhole (geoflow simulate --preset rig5-pinhole --out DIR): five 720x540 pinholes (front stereo, left, right, up) + IMU, 5-camera-inertial.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Usage: geoflow run --dataset DIR --config configs/sim_rig5_pinhole.yaml --out traj.txt
run:
  mode: realtime
dataset:
  format: euroc
imu:
  use_imu: true
mapping:
  keyframe_max_interval_s: 0.5
  local_window_size: 10
loop:
  enabled: true              # the build's default vocabulary unless loop.vocabulary or --vocabulary names one
