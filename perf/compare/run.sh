#!/usr/bin/env bash
# Issue 6: libidmp vs OctoMap + DynamicEDT3D vs an exact kd-tree nearest-point field, same inputs, same run.
# Builds the standalone tool (build_and_run.sh), runs every (method, resolution) in its own process, and
# writes perf/compare/COMPARE.md (+ compare.png, results.jsonl). Markdown also goes to stdout.
#   THREADS=1 (default; every method single-threaded)   QUERIES=4000 (per half, per evaluation frame)
#   SEVENSCENES=<dir> (default ../shared/data/7scenes-redkitchen; skipped if missing)   RES="0.02 0.05 0.1"
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
THREADS="${THREADS:-1}"
QUERIES="${QUERIES:-4000}"
RES="${RES:-0.02 0.05 0.1}"
SEVENSCENES="${SEVENSCENES:-$REPO/../shared/data/7scenes-redkitchen}"
BIN="$("$HERE/build_and_run.sh")"
OUT="$HERE/results.jsonl"
CMDS="$HERE/commands.txt"
: >"$OUT"
: >"$CMDS"
run() {
  echo "$*" | sed "s|$BIN|idmp_compare|" >>"$CMDS"
  echo "running: $*" >&2
  "$@" >>"$OUT"
}
for r in $RES; do
  for m in idmp octomap_edt kdtree; do
    run "$BIN" --method "$m" --res "$r" --scene ball_table --threads "$THREADS" --queries "$QUERIES"
  done
done
if [ -d "$SEVENSCENES" ]; then
  for r in $RES; do
    for m in idmp octomap_edt kdtree; do
      run "$BIN" --method "$m" --res "$r" --scene "7scenes:$SEVENSCENES" --frames 100 --threads "$THREADS" --queries "$QUERIES"
    done
  done
fi
/usr/bin/python3 "$HERE/report.py" "$OUT" "$CMDS" "$HERE/COMPARE.md" "$HERE/compare.png" "$REPO"
cat "$HERE/COMPARE.md"
