#!/usr/bin/env bash
# The build's default vocabulary (docs/vocabulary.md): fetches the photographs of
# data/vocabulary/photos.txt (scripts/fetch-vocabulary-photos.sh, cached in CACHE_DIR) and trains
# OUT with `geoflow vocab train` and an explicit seed. OUT is keyed by a hash of the manifest,
# the training parameters and the vocabulary format version, kept in OUT.key: while the key
# matches nothing is done, so relinking geoflow does not retrain, and a new manifest or new
# parameters do. Never fails the build: without the photos (no network) it warns, removes a
# stale OUT, and exits 0; geoflow then runs without a default vocabulary, as it did before.
# Usage: make-default-vocabulary.sh GEOFLOW OUT CACHE_DIR K LEVELS MAX_SIZE MAX_FEATURES SEED THREADS
set -uo pipefail

here=$(cd "$(dirname "$0")" && pwd)
if [ $# -ne 9 ]; then
  echo "usage: make-default-vocabulary.sh GEOFLOW OUT CACHE_DIR K LEVELS MAX_SIZE MAX_FEATURES SEED THREADS" >&2
  exit 2
fi
geoflow=$1 out=$2 cache=$3 k=$4 levels=$5 max_size=$6 max_features=$7 seed=$8 threads=$9
manifest="$here/../data/vocabulary/photos.txt"
# Bump with the binary layout's version in src/features/orb/vocabulary_io.h.
format_version=1
params="k=$k levels=$levels max_size=$max_size max_features=$max_features seed=$seed format=binary-v$format_version"
key=$( { sha256sum < "$manifest"; echo "$params"; } | sha256sum | cut -d' ' -f1)

if [ -f "$out" ] && [ "$(cat "$out.key" 2>/dev/null)" = "$key" ]; then
  exit 0  # up to date
fi
warn() {
  echo "" >&2
  echo "WARNING: default vocabulary: $*" >&2
  echo "WARNING: geoflow will run without one (no relocalization or loop closure unless --vocabulary is given)." >&2
  echo "" >&2
}
rm -f "$out" "$out.key"
mkdir -p "$(dirname "$out")" "$cache"
echo "default vocabulary: fetching the photographs of $manifest into $cache (cached)"
if ! bash "$here/fetch-vocabulary-photos.sh" "$cache" "$manifest"; then
  warn "could not gather the photographs (no network?); see $cache/fetch.log"
  exit 0
fi
echo "default vocabulary: training $out ($params)"
start=$(date +%s%N)
if ! "$geoflow" vocab train --image-list "$cache/photos.list" --out "$out.tmp" --k "$k" --levels "$levels" \
     --max-size "$max_size" --max-features "$max_features" --seed "$seed" --threads "$threads" \
     --format binary > "$out.log" 2>&1; then
  cat "$out.log" >&2
  rm -f "$out.tmp"
  warn "training failed; see $out.log"
  exit 0
fi
mv "$out.tmp" "$out"
echo "$key" > "$out.key"
awk -v a="$start" -v b="$(date +%s%N)" 'BEGIN { printf "default vocabulary: trained in %.1f s\n", (b - a) / 1e9 }' | tee -a "$out.log"
grep -E "words|descriptors" "$out.log" | sed 's/^/default vocabulary: /'
exit 0
