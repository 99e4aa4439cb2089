#!/usr/bin/env bash
# Builds the standalone comparison tool against an INSTALLED libidmp (find_package(idmp)).
#   IDMP_BUILD_DIR  an already-built libidmp build tree (default: <repo>/build)
#   IDMP_PREFIX     where to install it (default: /tmp/idmp-prefix-compare)
#   COMPARE_BUILD   build dir of this project (default: /tmp/idmp-compare-build)
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
IDMP_BUILD_DIR="${IDMP_BUILD_DIR:-$REPO/build}"
IDMP_PREFIX="${IDMP_PREFIX:-/tmp/idmp-prefix-compare}"
COMPARE_BUILD="${COMPARE_BUILD:-/tmp/idmp-compare-build}"
if [ ! -f "$IDMP_BUILD_DIR/libidmp/libidmp.a" ]; then
  echo "building libidmp (Release) in $IDMP_BUILD_DIR" >&2
  cmake -S "$REPO" -B "$IDMP_BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >&2
  cmake --build "$IDMP_BUILD_DIR" --target idmp >&2
fi
cmake --install "$IDMP_BUILD_DIR" --prefix "$IDMP_PREFIX" >/dev/null
cmake -S "$HERE" -B "$COMPARE_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$IDMP_PREFIX" \
  -DIDMP_SOURCE_DIR="$REPO" >&2
cmake --build "$COMPARE_BUILD" >&2
echo "$COMPARE_BUILD/idmp_compare"
