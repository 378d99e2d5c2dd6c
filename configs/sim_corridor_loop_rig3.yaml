# Simulator preset corridor-loop-rig3 (geoflow simulate --preset corridor-loop-rig3 --out DIR): the three fisheyes around a 30 x 12 m corridor ring.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Usage: geoflow run --dataset DIR --config configs/sim_corridor_loop_rig3.yaml --out traj.txt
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
  enabled: false
