#!/usr/bin/env bash
# Issue 6: libidmp vs OctoMap + DynamicEDT3D vs an exact kd-tree nearest-point field, same inputs, same run.
# Builds the standalone tool (build_and_run.sh: build-cmp -> /tmp/idmp-prefix-compare), runs every
# (repetition, scene, resolution, method) in its own process, and writes COMPARE.md, compare_<scene>.png,
# results.jsonl and commands.txt into OUT_DIR. Markdown also goes to stdout.
#   REPS=3          repetitions of every configuration (timing: median and min-max over them; accuracy is
#                   checked to be identical across them). Repetitions are the outer loop, so slow drifts of
#                   the shared machine's load hit every method alike.
#   THREADS=1       threads of every method (peers are single-threaded libraries anyway)
#   THREADS2=1      also run libidmp at --threads 2 (0 = off)
#   QUERIES=4000    per half (uniform / near-surface), per evaluation frame
#   RES="0.02 0.05 0.1"   SCENES="ball_table replica 7scenes"
#   REPLICA=<dir>   (default ../shared/data/replica-office0; skipped if the mesh/trajectory is missing)
#   REPLICA_EVERY=67 REPLICA_FRAMES=30   traj.txt poses 0, 67, ..., 1943: 30 frames over the whole trajectory
#   SEVENSCENES=<dir> (default ../shared/data/7scenes-redkitchen; skipped if missing)  SEVENSCENES_FRAMES=60 (frames 0-59; speed only)
#   OUT_DIR=<dir>   (default: this directory)
#   METHODS="idmp octomap_edt kdtree kdtree_all"   (kdtree_all: exact kd-tree over every point seen so far)
#   MAX_WALL_S=1500 time guard: a repetition is only started if the previous one's duration still fits,
#                   and no run starts after the limit (the report shows how many repetitions each row got)
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
REPS="${REPS:-3}"
THREADS="${THREADS:-1}"
THREADS2="${THREADS2:-1}"
QUERIES="${QUERIES:-4000}"
RES="${RES:-0.02 0.05 0.1}"
SCENES="${SCENES:-ball_table replica 7scenes}"
REPLICA="${REPLICA:-$REPO/../shared/data/replica-office0}"
REPLICA_EVERY="${REPLICA_EVERY:-67}"
REPLICA_FRAMES="${REPLICA_FRAMES:-30}"
SEVENSCENES="${SEVENSCENES:-$REPO/../shared/data/7scenes-redkitchen}"
SEVENSCENES_FRAMES="${SEVENSCENES_FRAMES:-60}"
OUT_DIR="${OUT_DIR:-$HERE}"
MAX_WALL_S="${MAX_WALL_S:-1500}"
METHODS="${METHODS:-idmp octomap_edt kdtree kdtree_all}"
mkdir -p "$OUT_DIR"
BIN="$("$HERE/build_and_run.sh")"
OUT="$OUT_DIR/results.jsonl"
CMDS="$OUT_DIR/commands.txt"
: >"$OUT"
: >"$CMDS"
T0=$(date +%s)
META="$OUT_DIR/meta.txt"
{
  echo "start_utc=$(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "load_start=$(cut -d' ' -f1-3 /proc/loadavg)"
  echo "commit=$(git -C "$REPO" rev-parse HEAD)"
  # The library is built from the working tree, so name what differs from the commit (outside perf/compare).
  echo "dirty_files=$(git -C "$REPO" status --porcelain --untracked-files=all -- . ':!perf/compare' | awk '{printf "%s`%s`", (NR>1?", ":""), $2}')"
  echo "diff_sha1=$( (git -C "$REPO" diff HEAD -- . ':!perf/compare'; git -C "$REPO" ls-files --others --exclude-standard -- . ':!perf/compare' | (cd "$REPO" && xargs -r cat)) | sha1sum | cut -c1-12)"
  echo "command=$(for v in REPS MAX_WALL_S METHODS THREADS2 RES SCENES REPLICA_EVERY REPLICA_FRAMES SEVENSCENES_FRAMES QUERIES; do printf '%s=%q ' "$v" "${!v}"; done)perf/compare/run.sh"
} >"$META"
run() {
  if (( $(date +%s) - T0 > MAX_WALL_S )); then echo "time guard: skipping $*" >&2; CUT=1; return 0; fi
  echo "$*" | sed "s|$BIN|idmp_compare|" >>"$CMDS"
  echo "[$(( $(date +%s) - T0 )) s] running: $(echo "$*" | sed "s|$BIN|idmp_compare|")" >&2
  "$@" >>"$OUT" || echo "FAILED (exit $?): $*" >&2
}
scene_args() {
  case "$1" in
    ball_table) echo "--scene ball_table" ;;
    replica) [ -f "$REPLICA/office0_mesh.ply" ] && [ -f "$REPLICA/traj.txt" ] &&
      echo "--scene replica:$REPLICA --every $REPLICA_EVERY --frames $REPLICA_FRAMES" ;;
    7scenes) [ -d "$SEVENSCENES" ] && echo "--scene 7scenes:$SEVENSCENES --frames $SEVENSCENES_FRAMES" ;;
  esac
  return 0
}
for s in $SCENES; do [ -n "$(scene_args "$s")" ] || echo "skipping scene $s (data not found)" >&2; done
CUT=0
REPS_DONE=0
LAST_REP_S=0
for ((rep = 0; rep < REPS; ++rep)); do
  TR=$(date +%s)
  if (( rep > 0 && TR - T0 + LAST_REP_S > MAX_WALL_S )); then
    echo "time guard: $rep of $REPS repetitions fit in MAX_WALL_S=$MAX_WALL_S" >&2; CUT=1; break
  fi
  for s in $SCENES; do
    sa="$(scene_args "$s")"
    [ -n "$sa" ] || continue
    for r in $RES; do
      for m in $METHODS; do
        # shellcheck disable=SC2086
        run "$BIN" --method "$m" --res "$r" $sa --threads "$THREADS" --queries "$QUERIES" --rep "$rep"
      done
      if [ "$THREADS2" = 1 ]; then
        # shellcheck disable=SC2086
        run "$BIN" --method idmp --res "$r" $sa --threads 2 --queries "$QUERIES" --rep "$rep"
      fi
    done
  done
  LAST_REP_S=$(( $(date +%s) - TR ))
  REPS_DONE=$((rep + 1))
done
echo "all runs: $(( $(date +%s) - T0 )) s wall" >&2
{
  echo "end_utc=$(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "load_end=$(cut -d' ' -f1-3 /proc/loadavg)"
  echo "wall_s=$(( $(date +%s) - T0 ))"
  echo "reps_done=$REPS_DONE"
  echo "time_guard_cut=$CUT"
} >>"$META"
/usr/bin/python3 "$HERE/report.py" "$OUT" "$CMDS" "$OUT_DIR/COMPARE.md" "$OUT_DIR" "$REPO"
cat "$OUT_DIR/COMPARE.md"
