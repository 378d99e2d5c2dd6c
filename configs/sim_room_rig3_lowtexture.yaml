# Simulator preset room-rig3-lowtexture (geoflow simulate --preset room-rig3-lowtexture --out DIR): the three fisheyes with nearly textureless walls.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Usage: geoflow run --dataset DIR --config configs/sim_room_rig3_lowtexture.yaml --out traj.txt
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
