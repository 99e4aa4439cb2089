#!/usr/bin/env bash
# perf/profile.sh SEQ [idmp run args...]
# Records a Linux `perf` profile (Debian package linux-perf) of `idmp run SEQ --out DIR ...`, then prints
# the top symbols by self time, those symbols grouped by mapper stage, and the per-stage medians of
# UpdateStats that `idmp run` writes into summary.json ("stages_ms_median").
#
# Environment:
#   IDMP_BIN        the idmp binary (default build/bin/idmp)
#   PROFILE_DIR     output folder (default build/profile/<SEQ name>); holds perf.data, run/, report.txt
#   PERF_FREQ       sampling frequency in Hz (default 499; odd so it does not beat with 1 kHz timers)
#   PERF_EVENT      event (default: cycles if the CPU exposes a PMU, else cpu-clock, see below)
#   PERF_CALLGRAPH  e.g. "dwarf" or "fp" to record call graphs too (default none: self time only, small files)
#   TOP             number of symbols listed (default 25)
# Example: perf/profile.sh ../shared/data/7scenes-redkitchen --frames 0:200 --threads 2 --resolution 0.02
set -euo pipefail
if [[ $# -lt 1 || $1 == -h || $1 == --help ]]; then
  sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
SEQ=$1; shift
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
IDMP_BIN=${IDMP_BIN:-$ROOT/build/bin/idmp}
PROFILE_DIR=${PROFILE_DIR:-$ROOT/build/profile/$(basename "$SEQ")}
PERF_FREQ=${PERF_FREQ:-499}
TOP=${TOP:-25}

command -v perf >/dev/null || { echo "profile.sh: 'perf' not found; install it with: apt-get install -y linux-perf" >&2; exit 1; }
[[ -x $IDMP_BIN ]] || { echo "profile.sh: '$IDMP_BIN' is not built (./scripts/build.sh or IDMP_BIN=...)" >&2; exit 1; }
[[ -e $SEQ ]] || { echo "profile.sh: sequence '$SEQ' does not exist" >&2; exit 1; }

# Which event can sample here: many VMs expose no hardware PMU (no cycles counter), then only the
# software cpu-clock timer works. Unprivileged users with perf_event_paranoid >= 2 may sample user space only.
paranoid=$(cat /proc/sys/kernel/perf_event_paranoid 2>/dev/null || echo unknown)
if [[ -z ${PERF_EVENT:-} ]]; then
  if perf stat -x, -e cycles true 2>&1 | grep -qiE 'not supported|not counted|<not'; then
    PERF_EVENT=cpu-clock
    echo "profile.sh: no hardware cycles counter (no PMU in this machine): sampling the software event cpu-clock" >&2
  else
    PERF_EVENT=cycles
  fi
fi
if [[ $(id -u) != 0 && $paranoid != unknown && $paranoid -ge 2 ]]; then
  PERF_EVENT="${PERF_EVENT}:u"
  echo "profile.sh: kernel.perf_event_paranoid=$paranoid and not root: user-space samples only ($PERF_EVENT)" >&2
fi

rm -rf "$PROFILE_DIR/run"; mkdir -p "$PROFILE_DIR"
cg=(); [[ -n ${PERF_CALLGRAPH:-} ]] && cg=(--call-graph "$PERF_CALLGRAPH")
echo "profile.sh: perf record -F $PERF_FREQ -e $PERF_EVENT ${cg[*]:-} -- $IDMP_BIN run $SEQ --out $PROFILE_DIR/run --quiet $*" >&2
perf record -q -F "$PERF_FREQ" -e "$PERF_EVENT" "${cg[@]}" -o "$PROFILE_DIR/perf.data" -- \
  "$IDMP_BIN" run "$SEQ" --out "$PROFILE_DIR/run" --quiet "$@"

perf report -i "$PROFILE_DIR/perf.data" --no-children --sort dso,symbol --stdio --percent-limit 0.05 2>/dev/null \
  > "$PROFILE_DIR/symbols.txt"
/usr/bin/python3 "$HERE/tools/profile_report.py" "$PROFILE_DIR/symbols.txt" "$PROFILE_DIR/run/summary.json" \
  --top "$TOP" --event "$PERF_EVENT" | tee "$PROFILE_DIR/report.txt"

# Flame graph: Debian ships no flame-graph generator (no FlameGraph scripts or inferno package), so none is
# drawn; with PERF_CALLGRAPH=dwarf, `perf script -i perf.data` output can be fed to any such tool.
echo "profile.sh: perf.data, symbols.txt, report.txt and run/ in $PROFILE_DIR" >&2
