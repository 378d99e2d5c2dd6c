# Simulator preset room-rig3-blackout (geoflow simulate --preset room-rig3-blackout --out DIR): the three fisheyes with cam1 black for 10 s; the other cameras carry the pose.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Usage: geoflow run --dataset DIR --config configs/sim_room_rig3_blackout.yaml --out traj.txt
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
