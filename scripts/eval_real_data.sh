#!/usr/bin/env bash
# Runs `geoflow run --deterministic` on every real recording found in the shared data folder,
# scores it with `geoflow eval --json` where there is ground truth, and prints one table.
# Usage: scripts/eval_real_data.sh [BUILD_DIR] [SHARED_DATA_DIR]   (defaults: build, ../shared/data,
# relative to the repository root; given paths are relative to the current folder). Outputs go to a
# new temporary folder; inputs are only read.
set -uo pipefail

REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${1:-$REPO/build}
DATA_DIR=${2:-$REPO/../shared/data}
case $BUILD_DIR in /*) ;; *) BUILD_DIR="$PWD/$BUILD_DIR" ;; esac
case $DATA_DIR in /*) ;; *) DATA_DIR="$PWD/$DATA_DIR" ;; esac
GEOFLOW="$BUILD_DIR/bin/geoflow"
if [ ! -x "$GEOFLOW" ]; then
  echo "eval_real_data: $GEOFLOW not found; build first (make build)" >&2
  exit 1
fi
if [ ! -d "$DATA_DIR" ]; then
  echo "eval_real_data: data folder $DATA_DIR not found" >&2
  exit 1
fi
# Debian's python3 has the standard library's json; a pyenv python3 on PATH may not be set up.
PYTHON=/usr/bin/python3
[ -x "$PYTHON" ] || PYTHON=$(command -v python3 || true)
if [ -z "$PYTHON" ]; then
  echo "eval_real_data: python3 not found (needed to read the JSON reports)" >&2
  exit 1
fi
OUT=$(mktemp -d "${TMPDIR:-/tmp}/geoflow_real_data.XXXXXX")
echo "eval_real_data: outputs in $OUT" >&2
COMMIT=$(git -C "$REPO" rev-parse --short HEAD 2>/dev/null || echo unknown)
echo "geoflow $COMMIT ($GEOFLOW), data $DATA_DIR, every run --deterministic"

# name | dataset folder (relative to DATA_DIR) | config ("" = none) | ground truth ("" = none)
RECORDINGS=(
  "tum_fr1_rpy_10s|tum_rgbd_freiburg1_rpy_first10s/rgbd_dataset_freiburg1_rpy|configs/tum_rgbd.yaml|tum_rgbd_freiburg1_rpy_first10s/rgbd_dataset_freiburg1_rpy/groundtruth.txt"
  "kitti_90_piece|kitti_odometry_piece/sequences/90||kitti_odometry_piece/poses/90.txt"
  "euroc_v101_micro|euroc_v101_micro|configs/euroc_stereo_inertial.yaml|"
)

ROWS=()
for rec in "${RECORDINGS[@]}"; do
  IFS='|' read -r name dataset config gt <<<"$rec"
  if [ ! -d "$DATA_DIR/$dataset" ]; then
    echo "eval_real_data: $name: $DATA_DIR/$dataset not found, skipped" >&2
    continue
  fi
  args=(run --dataset "$DATA_DIR/$dataset" --out "$OUT/$name.txt" --stats "$OUT/$name.stats.json" --deterministic --quiet)
  [ -n "$config" ] && args+=(--config "$REPO/$config")
  echo "eval_real_data: $name: geoflow ${args[*]}" >&2
  run_status=ok
  if ! "$GEOFLOW" "${args[@]}" >"$OUT/$name.run.log" 2>&1; then
    run_status="run failed (see $OUT/$name.run.log)"
  fi
  eval_json=""
  if [ "$run_status" = ok ] && [ -n "$gt" ]; then
    if "$GEOFLOW" eval --est "$OUT/$name.txt" --gt "$DATA_DIR/$gt" --json >"$OUT/$name.eval.json" 2>"$OUT/$name.eval.log"; then
      eval_json="$OUT/$name.eval.json"
    else
      eval_json="failed:$OUT/$name.eval.log"
    fi
  fi
  ROWS+=("$name|$run_status|$OUT/$name.stats.json|$OUT/$name.txt|$gt|$eval_json")
done

if [ ${#ROWS[@]} -eq 0 ]; then
  echo "eval_real_data: no recording found under $DATA_DIR" >&2
  exit 1
fi

"$PYTHON" - "${ROWS[@]}" <<'PY'
import json, math, sys

def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None

def extent(traj_path):
    """Largest distance of an estimated position from the first one (m), and the path length."""
    pts = []
    try:
        with open(traj_path) as f:
            for line in f:
                v = line.split()
                if len(v) == 8 and not line.startswith('#'):
                    pts.append(tuple(float(x) for x in v[1:4]))
    except OSError:
        return None, None
    if not pts:
        return None, None
    p0 = pts[0]
    ext = max(math.dist(p, p0) for p in pts)
    length = sum(math.dist(pts[i], pts[i - 1]) for i in range(1, len(pts)))
    return ext, length

header = ["recording", "mode", "ATE 6-DoF m", "ATE 7-DoF m (scale)", "KITTI t% / deg/100m", "losses", "maps",
          "with pose/frames", "track ms", "frame ms", "wall ms/frame", "est extent m", "gt length m"]
table = []
notes = []
for row in sys.argv[1:]:
    name, status, stats_path, traj_path, gt, eval_path = row.split('|')
    if status != "ok":
        table.append([name, status] + ["-"] * (len(header) - 2))
        continue
    s = load(stats_path) or {}
    frames = s.get("frames", 0)
    track_ms = (s.get("stages", {}).get("tracking", {}) or {}).get("mean_ms")
    frame_ms = (s.get("ms_per_frame") or {}).get("mean_ms")
    wall = s.get("wall_s")
    ext, _ = extent(traj_path)
    se3 = sim3 = kitti = gt_len = "-"
    if not gt:
        se3 = sim3 = "no ground truth"
    elif eval_path.startswith("failed:"):
        se3 = sim3 = "eval failed"
        notes.append(f"{name}: eval failed, see {eval_path[7:]}")
    else:
        e = load(eval_path) or {}
        ate = e.get("ate", {})
        se3 = f"{ate['se3']['rmse']:.4f}"
        sim3 = f"{ate['sim3']['rmse']:.4f} ({ate['sim3']['scale']:.3f})"
        gt_len = f"{e.get('gt_length_m', 0.0):.2f}"
        matched = e.get("matched", {})
        notes.append(f"{name}: {matched.get('count')} of {matched.get('est_count')} poses matched "
                     f"({matched.get('gt_count')} in the ground truth)")
        k = e.get("kitti")
        if k and k.get("count"):
            kitti = f"{k['trans_err_percent']:.2f} / {k['rot_err_deg_per_100m']:.2f}"
            lengths = ",".join(f"{l:g}" for l in k["lengths_m"])
            notes.append(f"{name}: KITTI metric over {k['count']} sub-sequences of {lengths} m"
                         + ("" if k["devkit_lengths"] else " (path shorter than 100 m: 10-80% of it)"))
    fmt = lambda v, spec: "-" if v is None else format(v, spec)
    table.append([name, s.get("mode", "?"), se3, sim3, kitti, str(s.get("tracking_losses", "?")),
                  str(s.get("maps", "?")), f"{s.get('frames_with_pose', '?')}/{frames}", fmt(track_ms, ".1f"),
                  fmt(frame_ms, ".1f"), fmt(None if not frames or wall is None else 1000.0 * wall / frames, ".1f"),
                  fmt(ext, ".3f"), gt_len])

widths = [max(len(r[i]) for r in [header] + table) for i in range(len(header))]
line = lambda r: "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |"
print(line(header))
print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
for r in table:
    print(line(r))
for n in notes:
    print(n)
PY
