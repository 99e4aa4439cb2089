#!/usr/bin/env bash
# Real-data fidelity runs of perf/eval_real (issue 11 item 4) on 7-Scenes redkitchen: the clean baseline
# and, with --robustness, the same with perturbed poses (1 cm / 0.5 deg per axis) and 5% pixel dropout.
# Each run writes OUT_DIR/<name>.json and OUT_DIR/<name>.txt (the table). Without the data: message, exit 0.
#   usage: IDMP_BUILD_DIR=build perf/run_fidelity.sh [--robustness] [OUT_DIR] [-- extra eval_real args]
#   e.g.   perf/run_fidelity.sh /tmp/fid -- --frames 0:250 --resolutions 0.02
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${IDMP_BUILD_DIR:-build}
DATA=${IDMP_SHARED_DATA_DIR:-../shared/data}/7scenes-redkitchen
ROBUST=0
OUT=/tmp/idmp_fidelity
EXTRA=()
while [ $# -gt 0 ]; do
  case "$1" in
    --robustness) ROBUST=1 ;;
    --) shift; EXTRA=("$@"); break ;;
    *) OUT=$1 ;;
  esac
  shift
done
if [ ! -d "$DATA" ]; then
  echo "run_fidelity: skipped (no data at $DATA)"
  exit 0
fi
BIN="$BUILD/perf/eval_real"
[ -x "$BIN" ] || { echo "run_fidelity: $BIN is not built (cmake --build $BUILD -j2 --target eval_real)" >&2; exit 1; }
mkdir -p "$OUT"
run() {
  local name=$1; shift
  echo "== $name: $BIN --data $DATA $* ${EXTRA[*]}"
  "$BIN" --data "$DATA" --out "$OUT/$name.json" "$@" "${EXTRA[@]}" | tee "$OUT/$name.txt"
}
run clean
if [ "$ROBUST" = 1 ]; then
  run perturbed --perturb-poses 0.01,0.5
  run dropout5 --dropout 0.05
fi
echo "run_fidelity: results in $OUT"
