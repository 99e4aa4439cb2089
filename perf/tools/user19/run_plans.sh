#!/bin/bash
# run_plans.sh IDMP WORK TAG MAP SCENE.json [OFFSET] [PLANNERS] [SEQ]: every pair of pairs.txt with `idmp plan --map MAP`
# (or `--seq SEQ` when SEQ is given, checked with the moving objects too), base shifted by OFFSET (x,y,z; the 50 km cell),
# each plan checked against the exact scene by user16/plan_check.py. One line per plan on stdout.
set -u
I=$1; W=$2; TAG=$3; MAP=$4; J=$5; OFF=${6:-0,0,0}; PL=${7:-"chomp rrtconnect reactive"}; SEQ=${8:-}
H=$(cd "$(dirname "$0")" && pwd); R=$(cd "$H/../../.." && pwd)
grep -v '^#' "$H/pairs.txt" | while read -r L ROB B ST GO; do
  B=$(/usr/bin/python3 -c "print(','.join('%.17g' % (float(a) + float(b)) for a, b in zip('$B'.split(','), '$OFF'.split(','))))")
  for P in $PL; do
    D=$W/plan_${TAG}_${L}_$P
    if [ -n "$SEQ" ]; then SRC=(--seq "$SEQ" --config "$R/perf/tools/user16/plan_30hz.json"); M="" ; M2=--dynamic
    else SRC=(--map "$MAP"); M2=""; fi
    "$I" plan "${SRC[@]}" --robot "$ROB" --planner "$P" --base "$B" --start "$ST" --goal "$GO" --out "$D" --threads 1 > "$D.log" 2>&1
    if [ -f "$D/summary.json" ]; then
      echo "$TAG x $L $P $(IDMP_PY=$R/build/python /usr/bin/python3 "$R/perf/tools/user16/plan_check.py" "$J" "$D" "$ROB" "$B" $M2)"
    else echo "$TAG x $L $P ERROR $(tail -1 "$D.log")"; fi
  done
done
