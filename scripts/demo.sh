#!/usr/bin/env bash
# README command 1: install dependencies, build, run the main job and print where its results are.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
export IDMP_BUILD_DIR=${IDMP_BUILD_DIR:-build}
./scripts/build.sh > /tmp/idmp-build.log 2>&1 || { tail -50 /tmp/idmp-build.log; exit 1; }
OUT=${1:-demo_out}
if [ -x "$IDMP_BUILD_DIR/bin/idmp_demo" ]; then
  "$IDMP_BUILD_DIR/bin/idmp_demo" --out "$OUT"
else
  "$IDMP_BUILD_DIR/examples/map_and_query"
fi
