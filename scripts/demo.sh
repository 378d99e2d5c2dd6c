#!/usr/bin/env bash
# geoflow demo: renders a short three-fisheye sequence with `geoflow simulate`, writes a preview
# contact sheet, and runs what exists end to end on it. Usage: scripts/demo.sh BUILD_DIR DEMO_DIR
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
SECONDS_SIM=4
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
    grep -qx "session2: false" "$rec" && grep -qx "image_scale: 1" "$rec" &&
    grep -qx "textures: procedural" "$rec" && grep -qx "complete: true" "$rec"
}

mkdir -p "$DEMO_DIR"
if matches; then
  echo "demo: $SEQ already holds $PRESET ($SECONDS_SIM s, seed $SEED, $RATE Hz); not rendering again"
else
  echo "demo: rendering $PRESET for $SECONDS_SIM s into $SEQ"
  "$GEOFLOW" simulate --preset "$PRESET" --seconds "$SECONDS_SIM" --seed "$SEED" --rate "$RATE" \
    --out "$SEQ" --preview "$PREVIEW"
fi

# Reader/writer consistency: the TUM and EuRoC ground truth of one simulation must agree
# exactly (ATE 0). No estimator runs here yet.
echo "demo: geoflow eval of groundtruth_body.tum against the EuRoC ground truth (must be 0)"
EVAL_OUT=$("$GEOFLOW" eval --est "$SEQ/groundtruth_body.tum" \
  --gt "$SEQ/mav0/state_groundtruth_estimate0/data.csv")
echo "$EVAL_OUT"
RMSE=$(echo "$EVAL_OUT" | sed -n 's/^ATE 6-DoF (SE3): *rmse \([0-9.eE+-]*\) m.*/\1/p' | head -n 1)
if [ -z "$RMSE" ]; then
  echo "demo: could not read the ATE from geoflow eval" >&2
  exit 1
fi
if ! awk -v r="$RMSE" 'BEGIN { exit !(r + 0 < 1e-6) }'; then
  echo "demo: ATE of ground truth against itself is $RMSE m, expected 0" >&2
  exit 1
fi

echo "demo: OK"
echo "demo: sequence  $SEQ (EuRoC layout, camchain.yaml, groundtruth_body.tum)"
echo "demo: preview   $PREVIEW"
