#!/bin/bash
# run_plans.sh IDMP WORK TAG [MAPSUFFIX] [PLANNERS] [LABEL_REGEX]: every pair of pairs.txt with `idmp plan --map`, checked
# against the exact scene. Maps: WORK/<scene>.<MAPSUFFIX>.map (default: the TAG's own). Needs build/python for the checks.
set -u
IDMP=$1; W=$2; TAG=$3; MS=${4:-$3}; PL=${5:-"chomp rrtconnect reactive"}; RX=${6:-.}
H=$(cd "$(dirname "$0")" && pwd); R=$(cd "$H/../../.." && pwd)
grep -v '^#' "$H/pairs.txt" | grep -E "^($RX)" | while read -r L S ROB B ST GO; do
  for P in $PL; do
    D=$W/plan_${TAG}_${MS}_${L}_$P
    "$IDMP" plan --map "$W/$S.$MS.map" --robot "$ROB" --planner "$P" --base "$B" --start "$ST" --goal "$GO" --out "$D" --threads 1 \
      > "$D.log" 2>&1 || true
    if [ -f "$D/summary.json" ]; then
      echo "$TAG $MS $L $P $(IDMP_PY=$R/build/python /usr/bin/python3 "$H/plan_check.py" "$R/perf/scenarios/$S.json" "$D" "$ROB" "$B")"
    else echo "$TAG $MS $L $P ERROR $(tail -1 "$D.log")"; fi
  done
done
