#!/usr/bin/env bash
# geoflow demo: renders a short three-fisheye sequence with `geoflow simulate` (and a preview contact
# sheet), runs the SLAM pipeline on it with loop closure, scores it against the ground truth, saves
# the map, and relocalizes a second session in that map, with no vocabulary to fetch or train. Usage: scripts/demo.sh BUILD_DIR DEMO_DIR
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: $0 BUILD_DIR DEMO_DIR" >&2
  exit 2
fi
BUILD_DIR=$1
DEMO_DIR=$2
GEOFLOW="$BUILD_DIR/bin/geoflow"
if [ ! -x "$GEOFLOW" ]; then
  echo "demo: $GEOFLOW not found; build first (make build)" >&2
  exit 1
fi

PRESET=room-rig3-fisheye
SECONDS_SIM=12
SEED=1
RATE=20
SEQ="$DEMO_DIR/$PRESET"
PREVIEW="$DEMO_DIR/$PRESET-preview.png"

# Skip rendering when the folder already holds a complete simulation with these parameters.
matches() {
  local rec="$SEQ/simulation.txt"
  [ -f "$rec" ] && [ -f "$PREVIEW" ] &&
    grep -qx "preset: $PRESET" "$rec" && grep -qx "seconds: $SECONDS_SIM" "$rec" &&
    grep -qx "seed: $SEED" "$rec" && grep -qx "camera_rate_hz: $RATE" "$rec" &&
    grep -qx "session2: false" "$rec" && grep -qx "image_scale: 0.5" "$rec" &&
    grep -qx "textures: procedural" "$rec" && grep -qx "complete: true" "$rec"
}

mkdir -p "$DEMO_DIR"
if matches; then
  echo "demo: $SEQ already holds $PRESET ($SECONDS_SIM s, seed $SEED, $RATE Hz); not rendering again"
else
  echo "demo: rendering $PRESET for $SECONDS_SIM s into $SEQ"
  "$GEOFLOW" simulate --preset "$PRESET" --seconds "$SECONDS_SIM" --seed "$SEED" --rate "$RATE" \
    --image-scale 0.5 --out "$SEQ" --preview "$PREVIEW"
fi

SESSION2="$DEMO_DIR/$PRESET-session2"
if [ ! -f "$SESSION2/simulation.txt" ] || ! grep -qx "complete: true" "$SESSION2/simulation.txt"; then
  echo "demo: rendering the second session (other trajectory and lighting) into $SESSION2"
  "$GEOFLOW" simulate --preset "$PRESET" --seconds 6 --seed "$SEED" --rate "$RATE" --session2 \
    --image-scale 0.5 --out "$SESSION2"
fi

# ATE 6-DoF rmse (m) from geoflow's summary line "ATE 6-DoF 0.0123 m, ...".
ate_of() { sed -n 's/.*ATE 6-DoF \([0-9.eE+-]*\) m.*/\1/p' | head -n 1; }
# Fails the demo unless $1 < $2.
below() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 < b + 0) }'; }

echo "demo: geoflow run (3-camera-inertial SLAM) on $SEQ"
RUN_OUT=$("$GEOFLOW" run --dataset "$SEQ" --config configs/sim_room_rig3_fisheye.yaml --deterministic \
  --out "$DEMO_DIR/trajectory.txt" --stats "$DEMO_DIR/stats.json" --save-map "$DEMO_DIR/room.map" --quiet 2>&1)
echo "$RUN_OUT"
RUN_ATE=$(echo "$RUN_OUT" | ate_of)
if [ -z "$RUN_ATE" ] || ! below "$RUN_ATE" 0.05; then
  echo "demo: ATE of the SLAM run is '${RUN_ATE}' m, expected < 0.05 m" >&2
  exit 1
fi

# No vocabulary flag anywhere: the run closes loops and saves the map with the build's default
# vocabulary (make build trains it from Debian's photographs), and the map names that vocabulary
# by checksum, so localize finds it without being told (docs/vocabulary.md).
echo "demo: geoflow localize of the second session in the saved map"
LOC_OUT=$("$GEOFLOW" localize --map "$DEMO_DIR/room.map" --dataset "$SESSION2" \
  --out "$DEMO_DIR/localized.txt" --stats "$DEMO_DIR/localize_stats.json" --deterministic \
  --map-trajectory "$DEMO_DIR/trajectory.txt" --map-dataset "$SEQ" --quiet 2>&1)
echo "$LOC_OUT"
if [ ! -s "$DEMO_DIR/localized.txt" ]; then
  echo "demo: the second session was not localized" >&2
  exit 1
fi

echo "demo: OK (trajectory $DEMO_DIR/trajectory.txt, map $DEMO_DIR/room.map, localized $DEMO_DIR/localized.txt)"
