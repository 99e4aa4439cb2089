#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan+UBSan) in their own build dir and runs each for a bounded time.
#   tests/fuzz/run_fuzzers.sh [SECONDS_PER_TARGET=60] [TARGET...]      targets: png pose intrinsics ply config map scenario
# Env: IDMP_FUZZ_BUILD_DIR (default build-fuzz), IDMP_JOBS (default 2), IDMP_FUZZ_COLLECT=1 copies crash
# inputs into tests/fuzz_regressions/<target>/ (then add them to the regression test, see its header),
# IDMP_FUZZ_KEEP_GOING=1 keeps fuzzing after a crash (-fork=1 -ignore_crashes=1) to find further ones.
# Exit status: 0 if no target crashed, 1 otherwise. Logs: $BUILD/logs/<target>.log.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SECS=${1:-60}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(png pose intrinsics ply config map scenario)
BUILD=${IDMP_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}

"$ROOT/scripts/setup.sh" >/dev/null
cmake -S "$ROOT/tests/fuzz" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$BUILD" -j "${IDMP_JOBS:-2}"
rm -rf "$BUILD/seeds"
"$BUILD/make_seeds" "$BUILD/seeds"

declare -A DICT=([ply]=ply.dict [config]=json.dict [intrinsics]=json.dict [scenario]=json.dict)
crashed=()
for t in "${TARGETS[@]}"; do
  corpus="$BUILD/corpus/$t" artifacts="$BUILD/artifacts/$t"
  mkdir -p "$corpus" "$artifacts" "$BUILD/logs"
  args=(-max_total_time="$SECS" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1
        -artifact_prefix="$artifacts/")
  [ -n "${DICT[$t]:-}" ] && args+=(-dict="$ROOT/tests/fuzz/${DICT[$t]}")
  [ "${IDMP_FUZZ_KEEP_GOING:-0}" = 1 ] && args+=(-fork=1 -ignore_crashes=1)
  echo "fuzz_$t: ${SECS}s"
  # The corpus dir comes first so new inputs accumulate there across runs; seeds are read only.
  if ! "$BUILD/fuzz_$t" "${args[@]}" "$corpus" "$BUILD/seeds/$t" >"$BUILD/logs/$t.log" 2>&1; then
    crashed+=("$t")
    grep -m3 -E "ERROR|SUMMARY|post-condition|terminate" "$BUILD/logs/$t.log" || true
    if [ "${IDMP_FUZZ_COLLECT:-0}" = 1 ]; then
      mkdir -p "$ROOT/tests/fuzz_regressions/$t"
      cp "$artifacts"/* "$ROOT/tests/fuzz_regressions/$t/"
    fi
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$BUILD/logs/$t.log" | tr '\n' ' ' || true
  echo
done
if [ ${#crashed[@]} -gt 0 ]; then
  echo "crashes in: ${crashed[*]} (inputs in $BUILD/artifacts/<target>/)"
  exit 1
fi
echo "no crashes"
