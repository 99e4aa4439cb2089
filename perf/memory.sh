#!/usr/bin/env bash
# perf/memory.sh: peak resident memory (GNU time -v, Debian package `time`) of `idmp run`.
#   1. 7-Scenes redkitchen frames 0:200, 2 threads, at 2 cm and 5 cm (issue 13 item 3);
#   2. growth with frame count on a simulated 1000-frame static scene (perf/scenarios/static_room_1000.json):
#      peak RSS after 250, 500 and 1000 frames. A static scene adds no new surface after the first frames, so
#      the map, and the memory, should stop growing.
# Environment: IDMP_BIN (default build/bin/idmp), DATA (default ../shared/data/7scenes-redkitchen beside the
# repo), OUT (default build/memory), RESOLUTIONS (default "0.02 0.05"), STATIC_RES (default 0.02).
# Prints one line per run: name, frames, resolution, peak RSS in MB, update_ms_median, train_points.
# The idmp CLI fixes glibc's mmap threshold at 1 MB and its trim threshold at 2 MB
# (apps/idmp/main.cpp, RESULTS sections 40, 44 and 46); IDMP_MALLOC_DEFAULTS=1 perf/memory.sh measures with
# glibc's defaults instead (the heap alone).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
IDMP_BIN=${IDMP_BIN:-$ROOT/build/bin/idmp}
DATA=${DATA:-$ROOT/../shared/data/7scenes-redkitchen}
OUT=${OUT:-$ROOT/build/memory}
RESOLUTIONS=${RESOLUTIONS:-0.02 0.05}
STATIC_RES=${STATIC_RES:-0.02}
[[ -x /usr/bin/time ]] || { echo "memory.sh: /usr/bin/time not found; install it with: apt-get install -y time" >&2; exit 1; }
[[ -x $IDMP_BIN ]] || { echo "memory.sh: '$IDMP_BIN' is not built (./scripts/build.sh or IDMP_BIN=...)" >&2; exit 1; }
mkdir -p "$OUT"

# run NAME SEQ RES FRAMES [more idmp run args]: one measured run, one line of output.
run() {
  local name=$1 seq=$2 res=$3 frames=$4; shift 4
  local dir="$OUT/$name"
  rm -rf "$dir"; mkdir -p "$dir"
  /usr/bin/time -v -o "$dir/time.txt" "$IDMP_BIN" run "$seq" --out "$dir/run" --frames "0:$frames" --threads 2 \
    --resolution "$res" --quiet "$@"
  local kb; kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$dir/time.txt")
  /usr/bin/python3 - "$name" "$frames" "$res" "$kb" "$dir/run/summary.json" <<'PY'
import json, sys
name, frames, res, kb, path = sys.argv[1:]
s = json.load(open(path))
print(f"{name:<22} frames={frames:<5} res={float(res)*100:.0f}cm  peak_rss_MB={int(kb)/1024:7.1f}  "
      f"update_ms_median={s['update_ms_median']:7.2f}  train_points={s['train_points']}")
PY
}

if [[ -d $DATA ]]; then
  for r in $RESOLUTIONS; do run "7scenes_${r}" "$DATA" "$r" 200; done
else
  echo "memory.sh: '$DATA' missing: 7-Scenes runs skipped" >&2
fi

STATIC_SEQ="$OUT/static_room_1000_seq"
if [[ ! -f $STATIC_SEQ/poses.txt ]]; then
  echo "memory.sh: simulating $HERE/scenarios/static_room_1000.json into $STATIC_SEQ (~320 MB of PNGs)" >&2
  "$IDMP_BIN" simulate "$HERE/scenarios/static_room_1000.json" --out "$STATIC_SEQ" --threads 2 >/dev/null
fi
for n in 250 500 1000; do run "static_${n}" "$STATIC_SEQ" "$STATIC_RES" "$n"; done
