#!/usr/bin/env bash
# perf/update_vs_resolution.sh: median update time per frame against the map resolution, for libidmp and for
# OctoMap+DynamicEDT3D, on the same 7-Scenes frames (issue 13 item 5).
#   libidmp: `idmp run SEQ --frames 0:FRAMES --threads IDMP_THREADS --resolution R` (update_ms_median of summary.json);
#   EDT3D:   `idmp_compare --method octomap_edt --scene 7scenes:SEQ --frames FRAMES --res R --threads 1`
#            (perf/compare; its update_ms_median: OctoMap insertion with ray casting + DynamicEDTOctomap::update).
# At every resolution and repetition the two methods run back to back (order swapped on odd repetitions), so
# each ratio libidmp/EDT3D is taken in one run on the same machine state. One process per run; both are also
# timed by GNU time for their peak RSS. Then perf/plot_update_vs_resolution.py draws the plot and the table.
# Environment:
#   IDMP_BIN     idmp CLI (default build/bin/idmp)
#   COMPARE_BIN  idmp_compare (default: built by perf/compare/build_and_run.sh with IDMP_BUILD_DIR=build, i.e.
#                against this checkout's build tree, installed into IDMP_PREFIX=/tmp/idmp-prefix-uvr)
#   DATA         7-Scenes sequence (default ../shared/data/7scenes-redkitchen beside the repo)
#   FRAMES       frames 0:FRAMES (default 200)
#   RESOLUTIONS  metres (default "0.02 0.03 0.05 0.08 0.10")
#   REPS         repetitions per resolution and method (default 1; the plot takes the median)
#   IDMP_THREADS threads of idmp run (default 2; EDT3D is single-threaded)
#   OUT          results directory (default build/update_vs_resolution): results.jsonl, meta.txt, table.md
#   PNG          plot (default perf/update_vs_resolution.png)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
IDMP_BIN=${IDMP_BIN:-$ROOT/build/bin/idmp}
DATA=${DATA:-$ROOT/../shared/data/7scenes-redkitchen}
FRAMES=${FRAMES:-200}
RESOLUTIONS=${RESOLUTIONS:-0.02 0.03 0.05 0.08 0.10}
REPS=${REPS:-1}
IDMP_THREADS=${IDMP_THREADS:-2}
OUT=${OUT:-$ROOT/build/update_vs_resolution}
PNG=${PNG:-$HERE/update_vs_resolution.png}
[[ -x /usr/bin/time ]] || { echo "update_vs_resolution.sh: /usr/bin/time not found (apt-get install -y time)" >&2; exit 1; }
[[ -x $IDMP_BIN ]] || { echo "update_vs_resolution.sh: '$IDMP_BIN' is not built (./scripts/build.sh or IDMP_BIN=...)" >&2; exit 1; }
[[ -d $DATA ]] || { echo "update_vs_resolution.sh: 7-Scenes sequence '$DATA' not found (DATA=...)" >&2; exit 1; }
DATA=$(cd "$DATA" && pwd)
if [[ -z ${COMPARE_BIN:-} ]]; then
  COMPARE_BIN=$(IDMP_BUILD_DIR=${IDMP_BUILD_DIR:-$ROOT/build} IDMP_PREFIX=${IDMP_PREFIX:-/tmp/idmp-prefix-uvr} \
    "$HERE/compare/build_and_run.sh")
fi
[[ -x $COMPARE_BIN ]] || { echo "update_vs_resolution.sh: '$COMPARE_BIN' is not executable" >&2; exit 1; }
mkdir -p "$OUT"
RESULTS="$OUT/results.jsonl"
: >"$RESULTS"
{
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "commit: $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$ROOT" diff --quiet 2>/dev/null || echo ' (+ local changes)')"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores"
  echo "load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "idmp: $IDMP_BIN ($IDMP_THREADS threads); EDT3D: $COMPARE_BIN (1 thread)"
  echo "data: $DATA frames 0:$FRAMES; resolutions: $RESOLUTIONS; reps: $REPS"
} >"$OUT/meta.txt"

# One line of results.jsonl per run: method, res, rep, update_ms_median, peak_rss_mb, map_points, load1.
run_idmp() {
  local res=$1 rep=$2 dir="$OUT/idmp_${1}_$2"
  rm -rf "$dir"
  /usr/bin/time -f %M -o "$dir.rss" "$IDMP_BIN" run "$DATA" --out "$dir" --frames "0:$FRAMES" \
    --threads "$IDMP_THREADS" --resolution "$res" --quiet
  /usr/bin/python3 - "$dir/summary.json" "$dir.rss" "$res" "$rep" "$IDMP_THREADS" >>"$RESULTS" <<'PY'
import json, os, sys
path, rss, res, rep, threads = sys.argv[1:]
s = json.load(open(path))
print(json.dumps({"method": "idmp", "res": float(res), "rep": int(rep), "threads": int(threads), "frames": s["frames"],
                  "update_ms_median": s["update_ms_median"], "peak_rss_mb": int(open(rss).read()) / 1024,
                  "map_points": s["train_points"], "load1": float(open("/proc/loadavg").read().split()[0])}))
PY
}
run_edt() {
  local res=$1 rep=$2 log="$OUT/edt_${1}_$2"
  /usr/bin/time -f %M -o "$log.rss" "$COMPARE_BIN" --method octomap_edt --scene "7scenes:$DATA" --frames "$FRAMES" \
    --res "$res" --threads 1 --rep "$rep" >"$log.json"
  /usr/bin/python3 - "$log.json" "$log.rss" >>"$RESULTS" <<'PY'
import json, sys
j = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])
print(json.dumps({"method": "octomap_edt", "res": j["res"], "rep": j["rep"], "threads": j["threads"], "frames": j["frames"],
                  "update_ms_median": j["update_ms_median"], "peak_rss_mb": int(open(sys.argv[2]).read()) / 1024,
                  "map_points": j["map_points"], "load1": float(open("/proc/loadavg").read().split()[0])}))
PY
}

for rep in $(seq 0 $((REPS - 1))); do
  for res in $RESOLUTIONS; do
    if ((rep % 2 == 0)); then run_idmp "$res" "$rep"; run_edt "$res" "$rep"; else run_edt "$res" "$rep"; run_idmp "$res" "$rep"; fi
    tail -n 2 "$RESULTS" >&2
  done
done
echo "load at end: $(cut -d' ' -f1-3 /proc/loadavg)" >>"$OUT/meta.txt"
/usr/bin/python3 "$HERE/plot_update_vs_resolution.py" "$RESULTS" --png "$PNG" --table "$OUT/table.md" --meta "$OUT/meta.txt"
