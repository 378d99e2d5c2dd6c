#!/usr/bin/env bash
# Gathers the photographs of data/vocabulary/photos.txt into OUTDIR/photos (flat, one file per
# manifest line, named <package>__<basename>) and writes OUTDIR/photos.list for
# `geoflow vocab train --image-list`. Installs nothing: a file already on this machine with the
# manifest's hash is copied; otherwise its package is fetched with `apt-get download` into
# OUTDIR/debs (kept, so a rebuild downloads nothing) and only the listed files are unpacked
# (dpkg-deb --fsys-tarfile | tar). Every file's SHA-256 is checked: a missing or changed file is a
# warning naming it and is skipped; fewer than MIN_PERCENT % (default 80) of the photos is an
# error (exit 1). Versions are not pinned (Debian updates the packages), only logged, with the
# download time and size, in OUTDIR/fetch.log.
# Usage: scripts/fetch-vocabulary-photos.sh OUTDIR [MANIFEST]
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
out=${1:?usage: fetch-vocabulary-photos.sh OUTDIR [MANIFEST]}
manifest=${2:-$here/../data/vocabulary/photos.txt}
min_percent=${MIN_PERCENT:-80}
[ -f "$manifest" ] || { echo "fetch-vocabulary-photos: no manifest $manifest" >&2; exit 1; }

mkdir -p "$out/photos" "$out/debs"
out=$(cd "$out" && pwd)
log="$out/fetch.log"
: > "$log"
say() { echo "fetch-vocabulary-photos: $*" | tee -a "$log" >&2; }
sha() { sha256sum "$1" | cut -d' ' -f1; }
elapsed() { awk -v a="$1" -v b="$(date +%s%N)" 'BEGIN { printf "%.1f", (b - a) / 1e9 }'; }

# Package -> its manifest lines, in manifest order.
declare -A lines_of=()
packages=()
total=0
while read -r pkg path hash rest; do
  case "$pkg" in ''|'#'*) continue ;; esac
  if [ -z "$hash" ] || [ -n "$rest" ]; then
    echo "fetch-vocabulary-photos: $manifest: bad line '$pkg $path $hash $rest' (want: package path sha256)" >&2
    exit 1
  fi
  [ -n "${lines_of[$pkg]+x}" ] || packages+=("$pkg")
  lines_of[$pkg]+="$path $hash"$'\n'
  total=$((total + 1))
done < "$manifest"

flat_name() { echo "${1}__$(basename "$2")"; }

# Unpacks the entries of need[] ("path hash") from the .deb $2 of package $1 into OUTDIR/photos;
# need[] keeps those that are missing or have another hash ($3 = warn: each one is a warning).
unpack_needed() {
  local pkg=$1 deb=$2 mode=$3 tmp entry path hash
  say "$pkg: version $(dpkg-deb -f "$deb" Version) from $(basename "$deb")"
  tmp=$(mktemp -d "$out/unpack.XXXXXX")
  local members=() left=()
  for entry in "${need[@]}"; do members+=("./${entry%% *}"); done
  # Missing members are reported per file below, not by tar.
  dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$tmp" "${members[@]}" 2>/dev/null || true
  for entry in "${need[@]}"; do
    path=${entry%% *}
    hash=${entry##* }
    if [ ! -f "$tmp/$path" ]; then
      [ "$mode" != warn ] || say "warning: $pkg has no $path (the package changed?): skipped"
      left+=("$entry")
    elif [ "$(sha "$tmp/$path")" != "$hash" ]; then
      [ "$mode" != warn ] || say "warning: $pkg $path has SHA-256 $(sha "$tmp/$path"), the manifest says $hash: skipped"
      left+=("$entry")
    else
      mv "$tmp/$path" "$out/photos/$(flat_name "$pkg" "$path")"
    fi
  done
  rm -rf "$tmp"
  need=("${left[@]+"${left[@]}"}")
}

start=$(date +%s%N)
downloaded_bytes=0
for pkg in "${packages[@]}"; do
  # Which of this package's photos are not yet in OUTDIR/photos with the right hash?
  need=()
  while read -r path hash; do
    [ -n "$path" ] || continue
    dest="$out/photos/$(flat_name "$pkg" "$path")"
    if [ -f "$dest" ] && [ "$(sha "$dest")" = "$hash" ]; then continue; fi
    # Installed on this machine (opencv-doc is a build dependency): same bytes, no download.
    if [ -f "/$path" ] && [ "$(sha "/$path")" = "$hash" ]; then
      cp "/$path" "$dest"
      continue
    fi
    need+=("$path $hash")
  done <<< "${lines_of[$pkg]}"
  if [ -n "$(dpkg-query -W -f='${Version}' "$pkg" 2>/dev/null || true)" ]; then
    say "$pkg: installed version $(dpkg-query -W -f='${Version}' "$pkg")"
  fi
  [ ${#need[@]} -gt 0 ] || continue

  # A cached .deb of an older version may no longer hold the listed files: then it is fetched
  # again, once, and what still does not match is a warning.
  deb=$(ls "$out/debs/${pkg}"_*.deb 2>/dev/null | head -1 || true)
  if [ -n "$deb" ]; then
    unpack_needed "$pkg" "$deb" quiet
    if [ ${#need[@]} -gt 0 ]; then
      say "$pkg: ${#need[@]} photo(s) not as listed in the cached $(basename "$deb"): fetching the package again"
      rm -f "$deb"
      deb=""
    fi
  fi
  [ ${#need[@]} -gt 0 ] || continue
  t0=$(date +%s%N)
  if ! (cd "$out/debs" && apt-get -o Acquire::http::Timeout=30 -o Acquire::Retries=1 download "$pkg" >> "$log" 2>&1); then
    say "warning: apt-get download $pkg failed (no network or no such package): skipping its ${#need[@]} photo(s)"
    continue
  fi
  deb=$(ls "$out/debs/${pkg}"_*.deb | head -1)
  bytes=$(stat -c %s "$deb")
  downloaded_bytes=$((downloaded_bytes + bytes))
  say "$pkg: downloaded $(basename "$deb") ($bytes bytes) in $(elapsed "$t0") s"
  unpack_needed "$pkg" "$deb" warn
done

# The list holds exactly the manifest's photos that passed the check, in manifest order.
: > "$out/photos.list.tmp"
found=0
for pkg in "${packages[@]}"; do
  while read -r path hash; do
    [ -n "$path" ] || continue
    dest="$out/photos/$(flat_name "$pkg" "$path")"
    if [ -f "$dest" ] && [ "$(sha "$dest")" = "$hash" ]; then
      echo "$dest" >> "$out/photos.list.tmp"
      found=$((found + 1))
    fi
  done <<< "${lines_of[$pkg]}"
done
mv "$out/photos.list.tmp" "$out/photos.list"
say "$found of $total photos in $out/photos; downloaded $downloaded_bytes bytes in $(elapsed "$start") s"
if [ $((found * 100)) -lt $((total * min_percent)) ]; then
  say "error: only $found of $total photos (need $min_percent %): see $log"
  exit 1
fi
