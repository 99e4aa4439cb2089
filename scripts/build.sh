#!/usr/bin/env bash
# Configures and builds libidmp into ${IDMP_BUILD_DIR:-build} with everything on and warnings as errors.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${IDMP_BUILD_DIR:-build}
JOBS=${IDMP_JOBS:-$(nproc)}
# ccache (from setup.sh) lets a second build directory of the same sources (test.sh's reduced
# combination, another checkout) reuse the objects; paths are taken relative to the checkout.
LAUNCHER=()
if command -v ccache >/dev/null 2>&1; then
  LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD} CCACHE_NOHASHDIR=1
  export CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-time_macros,include_file_mtime,include_file_ctime}
fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DIDMP_WERROR=ON \
  -DIDMP_BUILD_TESTS=ON -DIDMP_BUILD_EXAMPLES=ON -DIDMP_BUILD_PERF=ON -DIDMP_BUILD_PYTHON=ON \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 "${LAUNCHER[@]}" "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
