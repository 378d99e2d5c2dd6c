#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan, in the sanitizer build folder that
# `make asan` uses) and runs each for MINUTES minutes (default 10) on a copy of its seed corpus
# in fuzz/corpus/. Not part of ctest. Prints each target's final libFuzzer stats (executions,
# coverage); crash/leak/timeout inputs land in $WORK/<target>/artifacts/ and fail the script.
#   scripts/fuzz.sh [MINUTES] [TARGET...]     e.g. scripts/fuzz.sh 2 map vocabulary
# Env: ASAN_DIR (build-asan), JOBS (1), WORK (build-asan/fuzz-work).
set -uo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-10}
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(camchain euroc_csv tum_lists kitti config map vocabulary)
build=${ASAN_DIR:-build-asan}
work=${WORK:-$build/fuzz-work}
jobs=${JOBS:-1}

command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ is needed (libFuzzer)" >&2; exit 1; }
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
  -DCMAKE_CXX_COMPILER=clang++ -DGEOFLOW_SANITIZE=address,undefined -DGEOFLOW_FUZZ=ON \
  -DGEOFLOW_BUILD_BENCH=OFF > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$jobs" --target "${targets[@]/#/fuzz_}" || exit 1

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
summary=()
for t in "${targets[@]}"; do
  dir="$work/$t"
  rm -rf "$dir" && mkdir -p "$dir/corpus" "$dir/artifacts"
  cp fuzz/corpus/"$t"/* "$dir/corpus/"
  echo "== fuzz_$t: $minutes min"
  TMPDIR="$dir" "$build/fuzz/fuzz_$t" "$dir/corpus" -max_total_time=$((minutes * 60)) -timeout=5 \
    -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 -artifact_prefix="$dir/artifacts/" \
    > "$dir/log.txt" 2>&1
  rc=$?
  # The last status line: "#N DONE cov: C ft: F corp: ..." (or the crash report when rc != 0).
  last=$(grep -E '^#[0-9]+' "$dir/log.txt" | tail -1)
  crashes=$(find "$dir/artifacts" -type f | wc -l)
  summary+=("fuzz_$t: rc $rc, $crashes artifacts | $last")
  if [[ $rc -ne 0 || $crashes -ne 0 ]]; then
    status=1
    tail -40 "$dir/log.txt"
  fi
done
printf '%s\n' "${summary[@]}"
exit $status
