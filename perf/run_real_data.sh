#!/usr/bin/env bash
# Real-data evaluation (perf, not tests): `idmp run` on 7-Scenes redkitchen frames 0:200 at 5 cm and 2 cm
# with 2 threads (ms/frame from summary.json), then perf/eval_replica (Replica office0 rendered from its
# mesh, accuracy vs the exact mesh distance). The data is not part of the project: without
# ../shared/data this prints a message and exits 0.
#   usage: IDMP_BUILD_DIR=build perf/run_real_data.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${IDMP_BUILD_DIR:-build}
DATA=${IDMP_SHARED_DATA_DIR:-../shared/data}
OUT=${1:-/tmp/idmp_real_data}
if [ ! -d "$DATA" ]; then
  echo "run_real_data: skipped (no shared data at $DATA)"
  exit 0
fi
for bin in "$BUILD/bin/idmp" "$BUILD/perf/eval_replica"; do
  if [ ! -x "$bin" ]; then
    echo "run_real_data: $bin is not built (cmake --build $BUILD --target idmp_cli eval_replica)" >&2
    exit 1
  fi
done
mkdir -p "$OUT"

SEVEN="$DATA/7scenes-redkitchen"
if [ -d "$SEVEN" ]; then
  for res in 0.05 0.02; do
    run="$OUT/7scenes_res$res"
    SECONDS=0
    "$BUILD/bin/idmp" run "$SEVEN" --out "$run" --frames 0:200 --threads 2 --resolution "$res" 2>"$run.log" ||
      { echo "run_real_data: idmp run failed at --resolution $res:"; tail -3 "$run.log"; exit 1; }
    wall=$SECONDS
    python3 - "$run/summary.json" "$res" "$wall" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"7scenes-redkitchen 0:200 res {float(sys.argv[2]):.2f} m, {s['threads']} threads: update ms/frame "
      f"median {s['update_ms_median']:.1f} p95 {s['update_ms_p95']:.1f} mean {s['update_ms_mean']:.1f}; "
      f"query {s['query_us_per_point']:.3f} us/point; train points {s['train_points']}; wall {float(sys.argv[3]):.0f} s")
PY
  done
else
  echo "run_real_data: no $SEVEN, skipping idmp run"
fi

"$BUILD/perf/eval_replica" --data "$DATA/replica-office0" --out "$OUT/replica_office0.json"
echo "run_real_data: outputs in $OUT"
