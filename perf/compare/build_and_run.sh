#!/usr/bin/env bash
# Builds the standalone comparison tool against an INSTALLED libidmp (find_package(idmp)) and prints the
# path of the binary on stdout.
#   IDMP_BUILD_DIR  libidmp build tree of this comparison (default: <repo>/build-cmp). It is (re)built
#                   incrementally from the CURRENT working tree every time (library + CLI), so the
#                   numbers always belong to the files on disk. Other people's build dirs are never touched.
#   IDMP_PREFIX     where to install it (default: /tmp/idmp-prefix-compare)
#   COMPARE_BUILD   build dir of this project (default: /tmp/idmp-compare-build-cmp)
#   IDMP_JOBS       build parallelism (default 1: the box is shared)
#   IDMP_SRC        libidmp source tree (default: this checkout; a development copy can be given instead)
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
REPO="${IDMP_SRC:-$(cd "$HERE/../.." && pwd)}"
IDMP_BUILD_DIR="${IDMP_BUILD_DIR:-$REPO/build-cmp}"
IDMP_PREFIX="${IDMP_PREFIX:-/tmp/idmp-prefix-compare}"
COMPARE_BUILD="${COMPARE_BUILD:-/tmp/idmp-compare-build-cmp}"
JOBS="${IDMP_JOBS:-1}"
if [ ! -f "$IDMP_BUILD_DIR/build.ninja" ]; then
  echo "configuring libidmp (Release, library only) in $IDMP_BUILD_DIR" >&2
  cmake -S "$REPO" -B "$IDMP_BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DIDMP_BUILD_TESTS=OFF \
    -DIDMP_BUILD_EXAMPLES=OFF -DIDMP_BUILD_PERF=OFF -DIDMP_BUILD_PYTHON=OFF -DIDMP_BUILD_PLAN=OFF >&2
fi
cmake --build "$IDMP_BUILD_DIR" -j "$JOBS" >&2  # library + CLI (the install step wants both)
cmake --install "$IDMP_BUILD_DIR" --prefix "$IDMP_PREFIX" >/dev/null
cmake -S "$HERE" -B "$COMPARE_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$IDMP_PREFIX" \
  -DIDMP_SOURCE_DIR="$REPO" >&2
cmake --build "$COMPARE_BUILD" -j "$JOBS" >&2
echo "$COMPARE_BUILD/idmp_compare"
