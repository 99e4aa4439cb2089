#!/usr/bin/env bash
# README command 2: install dependencies, build from scratch, run every test (gtest, package export, pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
export IDMP_BUILD_DIR=${IDMP_BUILD_DIR:-build-test}
rm -rf "$IDMP_BUILD_DIR"
./scripts/build.sh
ctest --test-dir "$IDMP_BUILD_DIR" --output-on-failure -j "$(nproc)"
echo "test.sh: all tests passed"
