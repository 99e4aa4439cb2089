#!/usr/bin/python3
"""Plot per-frame update time (and map size) from one or more `idmp run` frames.csv files.

usage: perf/plot_timing.py RUN_DIR_OR_FRAMES_CSV [...] --out timing.png [--title TEXT]

Each input is a frames.csv (header frame,points_in,train_points,fused,removed,inserted,update_ms) or
the run directory holding it; the legend uses the directory name. The top panel shows update_ms per
frame with the run's median as a dashed line, the bottom panel the training points of the map.
"""
import argparse
import csv
import os
import statistics
import sys

import matplotlib

matplotlib.use("Agg")  # files only: works without a display
import matplotlib.pyplot as plt  # noqa: E402

HEADER = ["frame", "points_in", "train_points", "fused", "removed", "inserted", "update_ms"]


def read_frames(path):
    csv_path = os.path.join(path, "frames.csv") if os.path.isdir(path) else path
    try:
        with open(csv_path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        sys.exit(f"plot_timing: {csv_path}: {e.strerror}")
    if not rows or rows[0][: len(HEADER)] != HEADER:
        sys.exit(f"plot_timing: {csv_path}:1: expected header {','.join(HEADER)}")
    cols = {k: [] for k in HEADER}
    for n, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            for k, v in zip(HEADER, row):
                cols[k].append(float(v))
        except ValueError:
            sys.exit(f"plot_timing: {csv_path}:{n}: not a number in {row}")
    if not cols["frame"]:
        sys.exit(f"plot_timing: {csv_path}: no frames")
    label = os.path.basename(os.path.dirname(os.path.abspath(csv_path)))
    return label, cols


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("inputs", nargs="+", help="frames.csv files or run directories")
    ap.add_argument("--out", required=True, help="output PNG")
    ap.add_argument("--title", default="idmp run: update time per frame")
    args = ap.parse_args()

    fig, (ax_t, ax_n) = plt.subplots(2, 1, figsize=(9, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for path in args.inputs:
        label, c = read_frames(path)
        med = statistics.median(c["update_ms"])
        line, = ax_t.plot(c["frame"], c["update_ms"], lw=1, label=f"{label} (median {med:.1f} ms)")
        ax_t.axhline(med, color=line.get_color(), ls="--", lw=0.8)
        ax_n.plot(c["frame"], c["train_points"], lw=1, color=line.get_color())
    ax_t.set_ylabel("update [ms]")
    ax_t.set_title(args.title)
    ax_t.grid(alpha=0.3)
    ax_t.legend(fontsize=8)
    ax_n.set_ylabel("training points")
    ax_n.set_xlabel("frame")
    ax_n.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"plot_timing: wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
