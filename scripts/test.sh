#!/usr/bin/env bash
# README command 2: install dependencies, build from scratch, run every test (gtest, package export, pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
export IDMP_BUILD_DIR=${IDMP_BUILD_DIR:-build-test}
rm -rf "$IDMP_BUILD_DIR"
./scripts/build.sh
ctest --test-dir "$IDMP_BUILD_DIR" --output-on-failure -j "$(nproc)"
# A reduced option combination must build and pass as well: no libplan, no Python, no benchmarks
# (the CLI then reports `idmp plan` / `--robot` as not built; plan-only tests are left out).
REDUCED_DIR=${IDMP_BUILD_DIR}-reduced
rm -rf "$REDUCED_DIR"
IDMP_BUILD_DIR=$REDUCED_DIR ./scripts/build.sh -DIDMP_BUILD_PLAN=OFF -DIDMP_BUILD_PYTHON=OFF -DIDMP_BUILD_PERF=OFF
ctest --test-dir "$REDUCED_DIR" --output-on-failure -j "$(nproc)"
echo "test.sh: all tests passed"
