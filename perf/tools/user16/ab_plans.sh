#!/bin/bash
# ab_plans.sh BASE_IDMP NEW_IDMP WORK ROUNDS [PLANNERS] [LABEL_REGEX]: every pair of pairs.txt on the maps WORK/<scene>.base.map,
# base and new alternating pair by pair, ROUNDS times; one line per plan (run_plans.sh format) into WORK/ab.txt.
B=$1; N=$2; W=$3; K=${4:-1}; PL=${5:-"chomp rrtconnect reactive"}; RX=${6:-.}
H=$(cd "$(dirname "$0")" && pwd)
for k in $(seq 1 "$K"); do
  for L in $(grep -v "^#" "$H/pairs.txt" | awk "{print \$1}" | grep -E "^($RX)"); do
    "$H/run_plans.sh" "$B" "$W" "base$k" base "$PL" "$L "
    "$H/run_plans.sh" "$N" "$W" "new$k" base "$PL" "$L "
  done
done | tee "$W/ab.txt"
