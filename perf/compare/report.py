"""Turns results.jsonl from run.sh into COMPARE.md and compare_<scene>.png.

usage: report.py results.jsonl commands.txt COMPARE.md OUT_DIR REPO

Timing (update ms/frame, query us/point) is summarised over the repetitions as median [min-max] of the
per-run values (each run's update figure is itself the median over its frames). Accuracy is taken from
repetition 0 after checking that every repetition returned bit-identical answers (answer_digest).
"""
import json
import os
import platform
import re
import statistics
import subprocess
import sys

res_file, cmd_file, md_file, out_dir, repo = sys.argv[1:6]
rows = [json.loads(l) for l in open(res_file) if l.strip()]
cmds = [l.strip() for l in open(cmd_file) if l.strip()]
meta_file = os.path.join(out_dir, "meta.txt")
meta = dict(l.rstrip("\n").split("=", 1) for l in open(meta_file) if "=" in l) if os.path.exists(meta_file) else {}


def git(*a):
    return subprocess.run(["git", "-C", repo, *a], capture_output=True, text=True).stdout.strip()


commit = meta.get("commit") or git("rev-parse", "HEAD")
dirty = meta.get("dirty_files", "")
diff_sha = meta.get("diff_sha1", "")
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
NAMES = {"idmp": "libidmp", "octomap_edt": "OctoMap+DynamicEDT3D", "kdtree": "kd-tree (exact NN, current frame)",
         "kdtree_all": "kd-tree (exact NN, all frames)"}
SHORT = {"idmp": "libidmp", "octomap_edt": "OctoMap+EDT", "kdtree": "kd-tree cur", "kdtree_all": "kd-tree all"}
BANDS = ["0-0.1", "0.1-0.5", "0.5-2"]
SCENE_TITLE = {"ball_table": "ball_table (simulator, fixed camera, moving ball, exact ground truth)",
               "replica-office0": "Replica office0 (mesh rendered by idmp::sim along traj.txt, exact mesh distance)",
               "7scenes-redkitchen": "7-Scenes redkitchen (real Kinect depth, speed only: no ground truth)"}
SCENE_ORDER = ["ball_table", "replica-office0", "7scenes-redkitchen"]


def label(method, threads):
    return NAMES[method] + (f", {threads} threads" if threads > 1 else "")


def f(v, fmt="{:.2f}"):
    return "n/a" if v is None else fmt.format(v)


def cm(v):
    return "n/a" if v is None else "{:.2f}".format(100 * v)


def g3(v):
    """3 significant digits, for timings spanning 0.1 .. 1000."""
    if v is None:
        return "n/a"
    return f"{v:.3g}" if v < 100 else f"{v:.0f}"


# ---- group the runs: (scene, method, res, threads) -> list of runs over the repetitions
groups = {}
for r in rows:
    groups.setdefault((r["scene"], r["method"], r["res"], r["threads"]), []).append(r)
for k in groups:
    groups[k].sort(key=lambda r: r.get("rep", 0))


def order(k):
    s, m, res, t = k
    return (SCENE_ORDER.index(s) if s in SCENE_ORDER else 9, res, list(NAMES).index(m), t)


def stat(runs, key):
    v = [r[key] for r in runs if r.get(key) is not None]
    if not v:
        return None, None, None
    return statistics.median(v), min(v), max(v)


def tcell(runs, key):
    med, lo, hi = stat(runs, key)
    if med is None:
        return "n/a"
    return g3(med) if len(runs) == 1 else f"{g3(med)} [{g3(lo)}-{g3(hi)}]"


ACC_KEYS = [p + str(i) for p in ("rmse_", "mae_", "cos_", "vrmse_", "vmae_", "vcos_") for i in range(3)]


def deterministic(runs):
    digs = {r.get("answer_digest") for r in runs}
    acc = {tuple(r.get(k) for k in ACC_KEYS + ["map_points", "ghost_max", "ghost_last"]) for r in runs}
    return len(digs) == 1 and len(acc) == 1


nreps = max((len(v) for v in groups.values()), default=0)
out = []
out.append("# libidmp vs OctoMap + DynamicEDT3D vs exact kd-trees (issue 6)\n")
out.append(f"- machine: {platform.node()}, {cpu}, {os.cpu_count()} cores shared with two other engineers' builds "
           f"and runs; load average at start {meta.get('load_start', '?')}, at end {meta.get('load_end', '?')}; "
           f"{platform.platform()}, GCC, Release")
out.append(f"- run: {meta.get('start_utc', '?')} to {meta.get('end_utc', '?')}, {meta.get('wall_s', '?')} s wall "
           f"for all {len(rows)} runs")
out.append(f"- commit: `{commit}`" + (f" plus the uncommitted working-tree changes in {dirty} "
                                       f"(`git diff HEAD` sha1 `{diff_sha}`)" if dirty else " (clean working tree)"))
if meta.get("time_guard_cut") == "1":
    out.append(f"- **time guard:** only {meta.get('reps_done')} full repetitions fitted in the run's wall-clock limit; "
               "the `reps` column gives each row's count")
out.append(f"- repetitions: {nreps} per configuration; timings are **median [min-max] over the repetitions** of "
           "each run's median ms/frame (update) or mean us/point (query)")
out.append("- methods: libidmp (`Mapper`, default config at the resolution); OctoMap + DynamicEDT3D (Debian "
           "liboctomap-dev / libdynamicedt3d-dev through thin adapters); an exact nanoflann kd-tree over the current "
           "update's points; and (new) an exact kd-tree over every point seen so far (one running-mean point per voxel, "
           "never removed) - the exact nearest-point field of the same downsampled input")
out.append("- threads: `--threads 1` for every method (caps oneTBB for libidmp; OctoMap, DynamicEDT3D and the "
           "nanoflann kd-trees are single-threaded libraries, so they have no 2-thread row). The extra "
           "`libidmp, 2 threads` rows use `--threads 2` = both cores of the box; libidmp's queries are "
           "TBB-parallel too, so its 2-thread query figure is also parallel.")
out.append(f"- regenerate: `{meta.get('command', 'perf/compare/run.sh')}` (builds `build-cmp`, installs it into "
           "`/tmp/idmp-prefix-compare`, builds the tool in `/tmp/idmp-compare-build-cmp`)\n")

# ---- determinism
det_lines = []
for k in sorted(groups, key=order):
    runs = groups[k]
    if len(runs) > 1 and not deterministic(runs):
        det_lines.append(f"{k[0]} {label(k[1], k[3])} {100 * k[2]:.0f} cm: answers differ between repetitions")
t12 = []
for k in sorted(groups, key=order):
    s, m, res, t = k
    if m == "idmp" and t == 2 and (s, m, res, 1) in groups:
        same = groups[k][0].get("answer_digest") == groups[(s, m, res, 1)][0].get("answer_digest")
        t12.append(same)
out.append("**Determinism check:** " + (
    "every configuration returned bit-identical answers (distance and gradient at every evaluation query, "
    "plus map size and ghost counts) in all its repetitions" if not det_lines else "; ".join(det_lines)) +
    (", and libidmp at 2 threads answered bit-identically to 1 thread" if t12 and all(t12) else
     (f"; libidmp at 2 threads differs from 1 thread in {t12.count(False)} of {len(t12)} configurations" if t12 else ""))
    + ". Accuracy is therefore reported once.\n")

scenes = sorted({k[0] for k in groups}, key=lambda s: SCENE_ORDER.index(s) if s in SCENE_ORDER else 9)
for s in scenes:
    ks = sorted([k for k in groups if k[0] == s], key=order)
    r0 = groups[ks[0]][0]
    out.append(f"## {SCENE_TITLE.get(s, s)}\n")
    has_gt = "rmse_0" in r0
    if s == "ball_table":
        out.append(f"{r0['frames']} frames, one fixed camera. Errors at frames 9, 19, ..., 59 pooled; per evaluation "
                   f"frame {r0.get('queries_per_half')} uniform queries in [-1.2, 1.2] x [-1.0, 1.2] x [0, 2] m + "
                   "as many within 0.1 m of that frame's surfaces. `observed` = queries whose nearest surface the "
                   "camera sees in that frame (exact distance within 1 cm of the distance to the frame's dense "
                   "back-projection); `all` also scores never-observed surfaces (table underside, legs, floor under "
                   "the table), which no method can know.\n")
    elif s.startswith("replica"):
        ev = r0.get("eval_frames")
        out.append(f"{r0['frames']} frames: traj.txt poses 0, {r0.get('every')}, ..., {r0.get('last_pose')} (every "
                   f"{r0.get('every')}th of the {r0.get('traj_poses')} poses), 1200x680, f = 600 px, depth 0.1-{r0.get('depth_max_m')} m, rendered "
                   "noise-free from office0_mesh.ply by idmp::sim (Embree). Pose check: our render of pose 0 against "
                   f"the dataset's results/depth000000.png differs by {f(r0.get('frame0_vs_dataset_dz_median_mm'))} mm "
                   f"(median). Errors at frames 9, 19, ... and the last ({ev} evaluation frames) pooled; per "
                   f"evaluation frame {r0.get('queries_per_half')} uniform queries in the mesh's bounding box "
                   "(4.4 x 5.0 x 3.0 m; it is also the DynamicEDT3D box) + as many within 0.1 m of that frame's surfaces. "
                   "`observed` = a depth sample of some frame so far lies in the 3x3x3 1-cm cells around the query's "
                   "exact closest mesh point (the camera moves, the scene is static, so 'seen' means seen so far); "
                   "`all` also scores surfaces no frame has seen yet. Ground truth: exact closest point on the mesh "
                   "(the simulator's Embree point query).\n")
    else:
        out.append(f"Frames 0-{r0['frames'] - 1}. Query cost over {r0['queries']} queries at the last frame "
                   "(half uniform in the points' box + 0.3 m, half within 0.1 m of the last frame's surfaces).\n")
    out.append("**Speed and size.** Update = wall ms per frame, each method's own back-projection and "
               "downsampling included. Query = distance + gradient, us/point, over all evaluation queries.\n")
    out.append("| method | res cm | update ms/frame | update mean ms | query us/pt | map pts | peak RSS MB (base) | "
               "reps | answers identical across reps |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    for k in ks:
        runs = groups[k]
        r = runs[0]
        out.append(f"| {label(k[1], k[3])} | {100 * k[2]:.0f} | {tcell(runs, 'update_ms_median')} | "
                   f"{g3(stat(runs, 'update_ms_mean')[0])} | {tcell(runs, 'query_us_per_point')} | {r['map_points']} | "
                   f"{r['rss_peak_mb']:.0f} ({r['rss_base_mb']:.0f}) | {len(runs)} | "
                   f"{'yes' if deterministic(runs) else 'NO'} |")
    st_rows = [(k, groups[k][0]) for k in ks if k[1] == "idmp" and "idmp_ms_total" in groups[k][0]]
    if st_rows:
        out.append("\nlibidmp's own per-stage timing (mean ms per update, repetition 0, from `UpdateStats`) and point "
                   "bookkeeping over the run" + (" (a static scene: every removal is a point wrongly judged dynamic)"
                                                 if s != "ball_table" else "") + ":\n")
        out.append("| threads | res cm | points | frustum field | cull | query | rules | refit | total | points in | fused | "
                   "inserted | removed |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for k, r in st_rows:
            out.append(f"| {k[3]} | {100 * k[2]:.0f} | " + " | ".join(g3(r["idmp_ms_" + n]) for n in (
                "points", "frustum_field", "cull", "query", "rules", "refit", "total")) +
                f" | {r['idmp_points_in']} | {r['idmp_fused']} | {r['idmp_inserted']} | {r['idmp_removed']} |")
    out.append("")
    if has_gt:
        out.append("**Accuracy** (cm; cos = mean cosine between the normalised gradients, queries closer than 1 cm "
                   "to the surface excluded). libidmp's 2-thread answers are identical to 1 thread (see the check "
                   "above), so only 1-thread rows are shown.\n")
        out.append("| method | res cm | RMSE obs 0-0.1 | 0.1-0.5 | 0.5-2 | MAE obs 0-0.1 | 0.1-0.5 | 0.5-2 | "
                   "cos obs 0-0.1 | 0.1-0.5 | 0.5-2 | RMSE all 0-0.1 | 0.1-0.5 | 0.5-2 | MAE all 0-0.1 | 0.1-0.5 | "
                   "0.5-2 | cos all 0-0.1 | 0.1-0.5 | 0.5-2 |")
        out.append("|" + "---|" * 20)
        for k in ks:
            if k[3] != 1:
                continue
            r = groups[k][0]
            out.append("| " + " | ".join([label(k[1], k[3]), f"{100 * k[2]:.0f}"] +
                                         [cm(r[f"vrmse_{i}"]) for i in range(3)] + [cm(r[f"vmae_{i}"]) for i in range(3)] +
                                         [f(r[f"vcos_{i}"], "{:.3f}") for i in range(3)] +
                                         [cm(r[f"rmse_{i}"]) for i in range(3)] + [cm(r[f"mae_{i}"]) for i in range(3)] +
                                         [f(r[f"cos_{i}"], "{:.3f}") for i in range(3)]) + " |")
        out.append("\nQueries per band (observed): " + ", ".join(f"{b}: {r0['vn_' + str(i)]}" for i, b in enumerate(BANDS)) +
                   "; (all): " + ", ".join(f"{r0['n_' + str(i)]}" for i in range(3)) +
                   (". Invalid answers (non-finite or negative): " +
                    ", ".join(f"{SHORT[k[1]]} {100 * k[2]:.0f} cm: {sum(groups[k][0]['invalid_' + str(i)] for i in range(3))}"
                              for k in ks if k[3] == 1 and sum(groups[k][0]['invalid_' + str(i)] for i in range(3)))
                    if any(sum(groups[k][0]['invalid_' + str(i)] for i in range(3)) for k in ks) else
                    ". No method returned a non-finite or negative distance.") + "\n")
    if "ghost_max" in r0:
        out.append(f"**Ghosts of the moving ball.** The ball leaves its frame-0 volume (+2 cm) completely at frame "
                   f"{r0['ball_leaves_f0_frame']}. Ghosts = map points (training points, or occupied voxel centres for "
                   "OctoMap) within 2 cm of the ball's volume at any earlier frame whose exact distance to the current "
                   "scene exceeds 2 cm + half a voxel diagonal, counted after every update.\n")
        out.append("| method | res cm | ghosts max / mean / last frame | frame-0 volume ghost-free from frame | per frame |")
        out.append("|---|---|---|---|---|")
        for k in ks:
            if k[3] != 1:
                continue
            r = groups[k][0]
            out.append(f"| {label(k[1], k[3])} | {100 * k[2]:.0f} | {r['ghost_max']} / {r['ghost_mean']:.1f} / "
                       f"{r['ghost_last']} | {r['f0_clear_frame'] if r['f0_clear_frame'] < r['frames'] else 'never'} | `{' '.join(map(str, r['ghosts_per_frame']))}` |")
        out.append("")

# ---- where a peer wins (computed from the tables above)
out.append("## Where a peer wins, and by how much (computed from the tables above)\n")
out.append("libidmp at 1 thread against each peer, same scene and resolution (the two kd-trees are exact "
           "baselines rather than peer mappers, listed so the GP can be judged against exact nearest points). Timing counts as a win only if the "
           "repetition ranges do not overlap (otherwise `~`); accuracy as a win if the difference exceeds 5 % "
           "(otherwise `tie`). Ratios are peer-over-libidmp for costs and errors (below 1 = the peer is better).\n")
win_lines = []
for s in scenes:
    for res in sorted({k[2] for k in groups if k[0] == s}):
        ik = (s, "idmp", res, 1)
        if ik not in groups:
            continue
        I = groups[ik]
        parts = []
        for pm in ("octomap_edt", "kdtree", "kdtree_all"):
            pk = (s, pm, res, 1)
            if pk not in groups:
                continue
            P = groups[pk]
            items = []
            for key, what in (("update_ms_median", "update"), ("query_us_per_point", "query")):
                im, ilo, ihi = stat(I, key)
                pmed, plo, phi = stat(P, key)
                if im is None or pmed is None:
                    continue
                verdict = "~" if not (phi < ilo or plo > ihi) else ("**peer wins**" if pmed < im else "libidmp wins")
                unit = "ms" if what == "update" else "us"
                fac = im / pmed if pmed < im else pmed / im
                items.append(f"{what} {g3(pmed)} vs {g3(im)} {unit} ({fac:.1f}x {'faster' if pmed < im else 'slower'}, {verdict})")
            if "vrmse_0" in I[0]:
                ri, rp = I[0], P[0]
                for i, b in enumerate(BANDS):
                    a, c = rp[f"vrmse_{i}"], ri[f"vrmse_{i}"]
                    if a is None or c is None:
                        continue
                    v = "tie" if abs(a / c - 1) <= 0.05 else ("**peer wins**" if a < c else "libidmp wins")
                    items.append(f"RMSE obs {b} m {cm(a)} vs {cm(c)} cm (x{a / c:.2f}, {v})")
                for i, b in enumerate(BANDS[:1]):
                    a, c = rp[f"vcos_{i}"], ri[f"vcos_{i}"]
                    v = "tie" if abs(a - c) <= 0.01 else ("**peer wins**" if a > c else "libidmp wins")
                    items.append(f"cos obs {b} m {a:.3f} vs {c:.3f} ({v})")
            parts.append(f"  - {NAMES[pm]}: " + "; ".join(items))
        win_lines.append(f"- **{s} {100 * res:.0f} cm**\n" + "\n".join(parts))
        tk = (s, "idmp", res, 2)
        if tk in groups:
            im = stat(I, "update_ms_median")[0]
            tm = stat(groups[tk], "update_ms_median")[0]
            om = stat(groups.get((s, "octomap_edt", res, 1), []), "update_ms_median")[0]
            win_lines.append(f"  - libidmp at 2 threads: update {g3(tm)} ms ({im / tm:.2f}x its 1-thread speed)"
                             + (f"; OctoMap+EDT at 1 thread takes {om / tm:.2f}x as long" if om else "") +
                             f"; query {g3(stat(groups[tk], 'query_us_per_point')[0])} us/pt")
out.extend(win_lines)
out.append("")

out.append("## Exact commands (binary: /tmp/idmp-compare-build-cmp/idmp_compare)\n")
out.append("Each line ran once per repetition with `--rep 0 .. --rep N-1` appended (the flag only labels the "
           "output).\n")
out.append("```")
seen = []
for c in cmds:
    c2 = re.sub(r" --rep \d+", "", c)
    if c2 not in seen:
        seen.append(c2)
out.extend(seen)
out.append("```\n")
extra = os.path.join(os.path.dirname(os.path.abspath(md_file)), "NOTES.md")
if not os.path.exists(extra):
    extra = os.path.join(os.path.dirname(os.path.abspath(__file__)), "NOTES.md")
if os.path.exists(extra):
    out.append(open(extra).read())
open(md_file, "w").write("\n".join(out) + "\n")

# ---- plots: per scene one panel each for RMSE, gradient cosine, update and query cost against resolution
# (compare_<scene>.png), and all scenes as rows of compare.png.
def draw(s, ax):
    COL = {"idmp": "C0", "octomap_edt": "C1", "kdtree": "C2", "kdtree_all": "C3"}
    ks = [k for k in groups if k[0] == s]
    series = sorted({(k[1], k[3]) for k in ks}, key=lambda x: (list(NAMES).index(x[0]), x[1]))
    pi = 0
    if "rmse_0" in groups[ks[0]][0]:
        for m, t in series:
            if t != 1:
                continue
            rs = sorted([k for k in ks if k[1] == m and k[3] == t], key=lambda k: k[2])
            x = [100 * k[2] for k in rs]
            for i, st in enumerate(["o-", "s--", "^:"]):
                ax[0].plot(x, [100 * groups[k][0][f"vrmse_{i}"] for k in rs], st, color=COL[m], label=f"{SHORT[m]} {BANDS[i]} m")
                ax[1].plot(x, [groups[k][0][f"vcos_{i}"] for k in rs], st, color=COL[m], label=f"{SHORT[m]} {BANDS[i]} m")
        ax[0].set(xlabel="resolution (cm)", ylabel="distance RMSE, observed (cm)", yscale="log", title=f"{s}: distance RMSE")
        ax[1].set(xlabel="resolution (cm)", ylabel="mean gradient cosine, observed", title=f"{s}: gradient cosine")
        pi = 2
    for j, (key, yl, tt) in enumerate((("update_ms_median", "update ms/frame, median [min-max] of reps", "update"),
                                      ("query_us_per_point", "query us/point, median [min-max] of reps", "query"))):
        a = ax[pi + j]
        for m, t in series:
            rs = sorted([k for k in ks if k[1] == m and k[3] == t], key=lambda k: k[2])
            st = [stat(groups[k], key) for k in rs]
            a.errorbar([100 * k[2] for k in rs], [v[0] for v in st],
                       yerr=[[v[0] - v[1] for v in st], [v[2] - v[0] for v in st]], fmt="o-" if t == 1 else "D--",
                       color=COL[m], capsize=3, label=SHORT[m] + (f" {t} threads" if t > 1 else ""))
        a.set(xlabel="resolution (cm)", ylabel=yl, yscale="log", title=f"{s}: {tt} cost")
    for a in ax[:pi + 2]:
        a.grid(alpha=0.3)
        a.legend(fontsize=6)
    return pi + 2


try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for s in scenes:
        gt = "rmse_0" in groups[[k for k in groups if k[0] == s][0]][0]
        fig, axs = plt.subplots(2, 2, figsize=(10, 7.6)) if gt else plt.subplots(1, 2, figsize=(10, 3.9))
        draw(s, list(axs.flat))
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, f"compare_{s}.png"), dpi=100)
        plt.close(fig)
    fig, axs = plt.subplots(len(scenes), 4, figsize=(18, 3.9 * len(scenes)), squeeze=False)
    for row, s in zip(axs, scenes):
        used = draw(s, list(row))
        for a in row[used:]:
            a.axis("off")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "compare.png"), dpi=80)
    plt.close(fig)
except Exception as e:  # noqa: BLE001
    print("plot skipped:", e, file=sys.stderr)
