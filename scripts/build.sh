#!/usr/bin/env bash
# Configures and builds libidmp into ${IDMP_BUILD_DIR:-build} with everything on and warnings as errors.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${IDMP_BUILD_DIR:-build}
JOBS=${IDMP_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DIDMP_WERROR=ON \
  -DIDMP_BUILD_TESTS=ON -DIDMP_BUILD_EXAMPLES=ON -DIDMP_BUILD_PERF=ON -DIDMP_BUILD_PYTHON=ON \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
