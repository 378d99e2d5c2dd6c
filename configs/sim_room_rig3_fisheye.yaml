# Simulator preset room-rig3-fisheye (geoflow simulate --preset room-rig3-fisheye --out DIR): three 190 deg fisheyes (front, left, right; no overlap) + IMU, 3-camera-inertial.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Usage: geoflow run --dataset DIR --config configs/sim_room_rig3_fisheye.yaml --out traj.txt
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
tracking:
  # 10 Lucas-Kanade iterations instead of 30: tracking of the three fisheyes at full resolution
  # took 8.7 ms CPU median per multi-frame instead of 13.9 ms (bench/pipeline_bench, one core),
  # 60 s ATE 1.2 cm instead of 1.8 cm; the 15 s half-resolution test sequence gave 2.7 cm
  # instead of 1.7 cm.
  klt_max_iterations: 10
