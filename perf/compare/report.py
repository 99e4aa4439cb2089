"""Turns results.jsonl from run.sh into COMPARE.md and compare.png (RMSE and ms/frame vs resolution)."""
import json
import os
import platform
import subprocess
import sys

res_file, cmd_file, md_file, png_file, repo = sys.argv[1:6]
rows = [json.loads(l) for l in open(res_file) if l.strip()]
cmds = [l.strip() for l in open(cmd_file) if l.strip()]
commit = subprocess.run(["git", "-C", repo, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
dirty = subprocess.run(["git", "-C", repo, "status", "--porcelain", "perf/compare"], capture_output=True,
                       text=True).stdout.strip()
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
load = open("/proc/loadavg").read().split()[:3]
NAMES = {"idmp": "libidmp", "octomap_edt": "OctoMap+DynamicEDT3D", "kdtree": "kd-tree (exact NN, current frame)"}


def f(v, fmt="{:.2f}"):
    return "n/a" if v is None else fmt.format(v)


def cm(v):
    return "n/a" if v is None else "{:.2f}".format(100 * v)


out = []
out.append("# libidmp vs OctoMap + DynamicEDT3D vs exact kd-tree (issue 6)\n")
out.append(f"- machine: {platform.node()}, {cpu}, {os.cpu_count()} cores shared with other jobs, "
           f"load average at report time {' '.join(load)}; Debian 12, GCC, Release")
out.append(f"- commit: `{commit}`" + (" (perf/compare has uncommitted changes)" if dirty else ""))
out.append("- threads: every method single-threaded (`--threads 1` caps oneTBB for libidmp)")
out.append("- regenerate: `perf/compare/run.sh` (builds against `cmake --install build --prefix /tmp/idmp-prefix-compare`)\n")

sim = [r for r in rows if r["scene"] == "ball_table"]
if sim:
    out.append("## ball_table (simulator, 60 frames, exact ground truth)\n")
    out.append("Update = wall ms per frame (median; each method's own back-projection/downsampling included). "
               "Query = distance + gradient, us/point, over all evaluation queries. Errors in **cm** at frames "
               "9, 19, ..., 59 pooled, 4000 uniform + 4000 near-surface queries per frame. "
               "`vis` = only queries whose nearest surface is visible in that frame (exact distance within 1 cm "
               "of the distance to the frame's dense back-projection); `all` also scores never-observed "
               "surfaces (table underside, legs, floor under the table), which no method can know.\n")
    out.append("| method | res cm | update ms | query us/pt | RMSE vis 0-0.1 | 0.1-0.5 | 0.5-2 | MAE vis 0-0.1 | 0.1-0.5 | 0.5-2 "
               "| cos vis 0-0.1 | 0.1-0.5 | 0.5-2 | RMSE all 0-0.1 | 0.1-0.5 | 0.5-2 | cos all 0-0.1 "
               "| ghosts max / mean / last frame | frame-0 volume ghost-free from | map pts | peak RSS MB (base) |")
    out.append("|" + "---|" * 20)
    for r in sorted(sim, key=lambda r: (r["res"], r["method"])):
        out.append("| " + " | ".join([
            NAMES[r["method"]], f(100 * r["res"], "{:.0f}"), f(r["update_ms_median"]), f(r["query_us_per_point"]),
            cm(r["vrmse_0"]), cm(r["vrmse_1"]), cm(r["vrmse_2"]), cm(r["vmae_0"]), cm(r["vmae_1"]), cm(r["vmae_2"]),
            f(r["vcos_0"], "{:.3f}"), f(r["vcos_1"], "{:.3f}"), f(r["vcos_2"], "{:.3f}"),
            cm(r["rmse_0"]), cm(r["rmse_1"]), cm(r["rmse_2"]), f(r["cos_0"], "{:.3f}"),
            f"{r['ghost_max']} / {r['ghost_mean']:.1f} / {r['ghost_last']}", str(r["f0_clear_frame"]),
            str(r["map_points"]), f"{r['rss_peak_mb']:.0f} ({r['rss_base_mb']:.0f})"]) + " |")
    out.append("\nQueries per band (vis): " + ", ".join(
        f"{b}: {sim[0]['vn_' + str(i)]}" for i, b in enumerate(["0-0.1", "0.1-0.5", "0.5-2"])) +
        "; (all): " + ", ".join(f"{sim[0]['n_' + str(i)]}" for i in range(3)) + ".")
    out.append(f"The ball leaves its frame-0 volume (+2 cm) completely at frame {sim[0]['ball_leaves_f0_frame']}.\n")
    out.append("Ghosts: map points (training points, or occupied voxel centres for OctoMap) within 2 cm of the "
               "ball's volume at any earlier frame whose exact distance to the current scene exceeds 2 cm + half "
               "a voxel diagonal, counted after every update. Ghosts per frame:\n")
    for r in sorted(sim, key=lambda r: (r["res"], r["method"])):
        out.append(f"- {NAMES[r['method']]} {100 * r['res']:.0f} cm: `{' '.join(map(str, r['ghosts_per_frame']))}`")
    out.append("")

real = [r for r in rows if r["scene"] != "ball_table"]
if real:
    out.append("## 7-Scenes redkitchen frames 0-99 (speed only)\n")
    out.append("| method | res cm | update ms median | update ms mean | query us/pt | map pts | peak RSS MB (base) |")
    out.append("|---|---|---|---|---|---|---|")
    for r in sorted(real, key=lambda r: (r["res"], r["method"])):
        out.append(f"| {NAMES[r['method']]} | {100 * r['res']:.0f} | {f(r['update_ms_median'])} | "
                   f"{f(r['update_ms_mean'])} | {f(r['query_us_per_point'])} | {r['map_points']} | "
                   f"{r['rss_peak_mb']:.0f} ({r['rss_base_mb']:.0f}) |")
    out.append("")

out.append("## Exact commands (binary: /tmp/idmp-compare-build/idmp_compare)\n")
out.append("```")
out.extend(cmds)
out.append("```\n")
extra = os.path.join(os.path.dirname(md_file), "NOTES.md")
if os.path.exists(extra):
    out.append(open(extra).read())
open(md_file, "w").write("\n".join(out) + "\n")

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for m in NAMES:
        rs = sorted([r for r in sim if r["method"] == m], key=lambda r: r["res"])
        if not rs:
            continue
        x = [100 * r["res"] for r in rs]
        ax[0].plot(x, [100 * r["vrmse_0"] for r in rs], "o-", label=NAMES[m] + " 0-0.1 m")
        ax[0].plot(x, [100 * r["vrmse_1"] for r in rs], "s--", label=NAMES[m] + " 0.1-0.5 m")
        ax[1].plot(x, [r["update_ms_median"] for r in rs], "o-", label=NAMES[m] + " ball_table")
        rr = sorted([r for r in real if r["method"] == m], key=lambda r: r["res"])
        if rr:
            ax[1].plot([100 * r["res"] for r in rr], [r["update_ms_median"] for r in rr], "^:",
                       label=NAMES[m] + " 7-Scenes")
    ax[0].set(xlabel="resolution (cm)", ylabel="distance RMSE, visible-nearest queries (cm)", title="ball_table accuracy")
    ax[1].set(xlabel="resolution (cm)", ylabel="update ms/frame (median, 1 thread)", yscale="log", title="update cost")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png_file, dpi=110)
except Exception as e:  # noqa: BLE001
    print("plot skipped:", e, file=sys.stderr)
