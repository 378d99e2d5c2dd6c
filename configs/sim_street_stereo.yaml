# Simulator preset street-stereo-10hz (geoflow simulate --preset street-stereo-10hz --out DIR): KITTI-like 1241x376 stereo (0.54 m baseline) + IMU at 10 Hz, driving at 10-13 m/s, stereo-inertial.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Usage: geoflow run --dataset DIR --config configs/sim_street_stereo.yaml --out traj.txt
run:
  mode: realtime
dataset:
  format: euroc
imu:
  use_imu: true
mapping:
  # At 10 Hz and ~11 m/s a keyframe every 3 frames is one every ~3 m.
  keyframe_max_interval_s: 0.3
  local_window_size: 10
loop:
  enabled: true              # the build's default vocabulary unless loop.vocabulary or --vocabulary names one
