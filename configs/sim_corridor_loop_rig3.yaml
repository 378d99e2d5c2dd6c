# Simulator preset corridor-loop-rig3 (geoflow simulate --preset corridor-loop-rig3 --out DIR): the three fisheyes around a 30 x 12 m corridor ring.
# Pixel-sized options (pyramid, flow window, search radius, keyframe parallax) are left to the
# defaults derived from the calibration, so the file suits any --image-scale.
# Loop closure needs a vocabulary (docs/vocabulary.md, docs/loop_closure.md): the default one the
# build trains, unless loop.vocabulary: FILE (e.g. ORBvoc.txt) or --vocabulary names another.
# Without any (loop.vocabulary: none, or no default) loop closure is off, with a warning.
# Usage: geoflow run --dataset DIR --config configs/sim_corridor_loop_rig3.yaml --out traj.txt
run:
  mode: realtime
dataset:
  format: euroc
imu:
  use_imu: true
mapping:
  keyframe_max_interval_s: 0.5
  # ~8 keyframes a second on this rig (the side cameras' parallax): 30 keyframes keep ~4 s of the
  # straights in local VI-BA. ATE 6-DoF with loop closure (half resolution, seed 1): 0.145 m with
  # the default 10, 0.043 m with 20, 0.039 m with 30 (0.143 m without loop closure). Before the
  # tracker's anchor alignment and the output fix: 0.206 m with 20, 0.080 m with 30, 0.096 m with
  # 40 (at 2x the BA time).
  local_window_size: 30
loop:
  enabled: true
  retrieval: unified
  min_keyframe_gap: 30
  min_time_gap_s: 5.0
  consistency_queries: 3
  global_ba: true
