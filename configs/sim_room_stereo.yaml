# Simulator preset room-stereo (geoflow simulate --preset room-stereo --out DIR): 752x480 stereo pair (11 cm) + IMU, stereo-inertial.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Usage: geoflow run --dataset DIR --config configs/sim_room_stereo.yaml --out traj.txt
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
