run:
  mode: deterministic
  seed: 3
dataset:
  start_s: 1.5
  image_bits: 12
features:
  max_keypoints_per_camera: 200
loop:
  enabled: true
output:
  trajectory_frame: camera
