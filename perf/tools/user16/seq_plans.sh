#!/bin/bash
# seq_plans.sh IDMP WORK TAG [PLANNERS] [LABEL_REGEX]: `idmp plan --seq` (map built and plan adapted frame by frame) for the
# pairs of pairs.txt, on the simulated sequences WORK/<scene>; checked against the static scene and, with the moving objects
# at each waypoint's time, the whole scene (plan_check.py --dynamic). The robot runs one update per frame (plan_30hz.json: 1/30 s),
# so robot time is sequence time.
IDMP=$1; W=$2; TAG=$3; PL=${4:-"chomp reactive"}; RX=${5:-person}
H=$(cd "$(dirname "$0")" && pwd); R=$(cd "$H/../../.." && pwd)
grep -v '^#' "$H/pairs.txt" | grep -E "^($RX)" | while read -r L S ROB B ST GO; do
  for P in $PL; do
    D=$W/seq_${TAG}_${L}_$P
    "$IDMP" plan --seq "$W/$S" --robot "$ROB" --planner "$P" --base "$B" --start "$ST" --goal "$GO" --out "$D" --threads 1 --config "$H/plan_30hz.json" > "$D.log" 2>&1
    if [ -f "$D/summary.json" ]; then
      for M in "" --dynamic; do
        echo "$TAG $L $P ${M:-static} $(IDMP_PY=$R/build/python /usr/bin/python3 "$H/plan_check.py" "$R/perf/scenarios/$S.json" "$D" "$ROB" "$B" $M)"
      done
    else echo "$TAG $L $P ERROR $(tail -1 "$D.log")"; fi
  done
done
