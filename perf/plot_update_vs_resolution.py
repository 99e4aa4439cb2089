#!/usr/bin/env python3
"""Plot of median update time per frame against resolution, libidmp vs OctoMap+DynamicEDT3D (issue 13 item 5).

Input: results.jsonl of perf/update_vs_resolution.sh (one JSON object per run: method, res, rep,
update_ms_median, peak_rss_mb, map_points). Repetitions are reduced by their median; the ratio libidmp/EDT3D
is taken per repetition first (both ran back to back) and then its median, so a slow phase of the machine that
hit one pair does not skew it. Writes a PNG (log-y ms per frame, and the ratio with the targets of issue 13
item 1: <= 0.08x at 5 cm, <= 0.10x at 2 cm) and a Markdown table, which is also printed.

    /usr/bin/python3 perf/plot_update_vs_resolution.py build/update_vs_resolution/results.jsonl \
        --png perf/update_vs_resolution.png --table build/update_vs_resolution/table.md
"""
import argparse
import json
import statistics
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METHODS = {"idmp": "libidmp (idmp run)", "octomap_edt": "OctoMap + DynamicEDT3D"}
TARGETS = {0.05: 0.08, 0.02: 0.10}  # issue 13 item 1: libidmp/EDT3D at 5 cm and 2 cm


def load(path, run_id=0):
    runs = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                r = json.loads(line)
                runs.append({k: r[k] for k in ("method", "res", "rep", "frames", "update_ms_median", "peak_rss_mb",
                                               "map_points")}
                            | {"threads": r.get("threads"), "run": run_id})
            except (ValueError, KeyError) as e:
                raise SystemExit(f"{path}:{n}: not a result line of update_vs_resolution.sh ({e})")
    if not runs:
        raise SystemExit(f"{path}: no results")
    return runs


def summarise(runs):
    """Rows per resolution: medians per method and the median of the per-repetition ratios."""
    by = defaultdict(list)
    for r in runs:
        by[(r["method"], round(r["res"], 4))].append(r)
    rows = []
    for res in sorted({k[1] for k in by}):
        row = {"res": res}
        for m in METHODS:
            rs = by.get((m, res), [])
            row[m] = {
                "n": len(rs),
                "ms": statistics.median(r["update_ms_median"] for r in rs) if rs else None,
                "rss": statistics.median(r["peak_rss_mb"] for r in rs) if rs else None,
                "points": statistics.median(r["map_points"] for r in rs) if rs else None,
                "threads": rs[0]["threads"] if rs else None,
            }
        # A pair is one repetition of one results file (merged files reuse repetition numbers).
        a = {(r["run"], r["rep"]): r["update_ms_median"] for r in by.get(("idmp", res), [])}
        b = {(r["run"], r["rep"]): r["update_ms_median"] for r in by.get(("octomap_edt", res), [])}
        ratios = [a[k] / b[k] for k in a if k in b and b[k] > 0]
        row["ratio"] = statistics.median(ratios) if ratios else None
        row["ratios"] = ratios
        rows.append(row)
    return rows


def fmt(v, spec):
    return "-" if v is None else format(v, spec)


def table(rows):
    out = ["| resolution | libidmp ms/frame | EDT3D ms/frame | libidmp / EDT3D | target | libidmp peak RSS | "
           "EDT3D peak RSS | libidmp train points | EDT3D occupied voxels | runs |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        i, e = r["idmp"], r["octomap_edt"]
        target = TARGETS.get(round(r["res"], 3))
        ratio = fmt(r["ratio"], ".3f") + "x" if r["ratio"] is not None else "-"
        if len(r["ratios"]) > 1:
            ratio += f" ({min(r['ratios']):.3f}-{max(r['ratios']):.3f})"
        out.append(f"| {r['res'] * 100:g} cm | {fmt(i['ms'], '.1f')} | {fmt(e['ms'], '.1f')} | {ratio} | "
                   f"{'<= %.2fx' % target if target else ''} | {fmt(i['rss'], '.1f')} MB | {fmt(e['rss'], '.1f')} MB | "
                   f"{fmt(i['points'], '.0f')} | {fmt(e['points'], '.0f')} | {i['n']} + {e['n']} |")
    return "\n".join(out) + "\n"


def plot(rows, png, title):
    res_cm = [r["res"] * 100 for r in rows]
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for m, style in (("idmp", "o-"), ("octomap_edt", "s--")):
        pts = [(x, r[m]["ms"]) for x, r in zip(res_cm, rows) if r[m]["ms"] is not None]
        if pts:
            thr = next((r[m]["threads"] for r in rows if r[m]["threads"]), None)
            ax.plot(*zip(*pts), style, label=f"{METHODS[m]}, {thr} thread{'s' if thr != 1 else ''}")
    ax.set_yscale("log")
    ax.set_ylabel("median update time per frame [ms]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title(title, fontsize=9)
    pts = [(x, r["ratio"]) for x, r in zip(res_cm, rows) if r["ratio"] is not None]
    if pts:
        axr.plot(*zip(*pts), "o-", color="black", label="libidmp / EDT3D")
        for res, target in TARGETS.items():
            axr.plot([res * 100], [target], "v", color="red", ms=8)
        axr.plot([], [], "v", color="red", label="target (issue 13 item 1)")
    axr.set_yscale("log")
    axr.set_ylabel("ratio")
    axr.set_xlabel("resolution [cm]")
    axr.grid(True, which="both", alpha=0.3)
    axr.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=90)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", nargs="+", help="results.jsonl files (several are merged)")
    p.add_argument("--png", required=True)
    p.add_argument("--table")
    p.add_argument("--meta", help="meta.txt of the run (its first lines go into the plot title)")
    p.add_argument("--note", help="one more line for the plot title (e.g. which runs were merged)")
    a = p.parse_args(argv)
    runs = [r for i, path in enumerate(a.results) for r in load(path, i)]
    if len({r["frames"] for r in runs}) > 1:
        raise SystemExit(f"results mix frame counts {sorted({r['frames'] for r in runs})}: merge runs of one FRAMES only")
    rows = summarise(runs)
    title = "7-Scenes redkitchen, update time vs resolution"
    if a.meta:
        meta = dict(line.split(": ", 1) for line in open(a.meta).read().splitlines() if ": " in line)
        title += f"\n{meta.get('commit', '')}, {meta.get('date', '')}, {meta.get('data', '').split(';')[0].split('/')[-1]}"
    if a.note:
        title += f"\n{a.note}"
    plot(rows, a.png, title)
    text = table(rows)
    if a.table:
        open(a.table, "w").write(text)
    sys.stdout.write(text)
    print(f"plot: {a.png}")


if __name__ == "__main__":
    main()
