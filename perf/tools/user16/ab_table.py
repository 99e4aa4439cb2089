"""ab_table.py AB.txt: per scene and planner, successes, false successes, smallest true clearance of a success and the
median planning_ms over the pairs both binaries solved (medians over rounds per pair first)."""
import re, sys, collections
import numpy as np
R = collections.defaultdict(list)
for line in open(sys.argv[1]):
    f = line.split()
    if len(f) < 5 or "success=" not in line: continue
    tag, pair, planner = f[0], f[2], f[3]
    side = "base" if tag.startswith("base") else "new"
    kv = dict(re.findall(r"(\w+)=(-?[\d.]+)", line))
    R[(pair, planner, side)].append((int(kv["success"]), float(kv["ms"]), float(kv["true"]), "FALSE SUCCESS" in line))
scenes = sorted({re.sub(r"\d+$", "", p) for p, _, _ in R})
print("| scene | planner | successes base | successes new | false successes base / new | min true clearance of a success base / new (cm) | median ms, pairs both solved: base / new |")
print("|---|---|---|---|---|---|---|")
for sc in scenes:
    for pl in ("chomp", "rrtconnect", "reactive"):
        pairs = sorted({p for p, q, _ in R if q == pl and re.sub(r"\d+$", "", p) == sc})
        if not pairs: continue
        cell = {}
        for side in ("base", "new"):
            runs = [r for p in pairs for r in R[(p, pl, side)]]
            ok = [r for r in runs if r[0]]
            cell[side] = (f"{len(ok)}/{len(runs)}", sum(r[3] for r in runs), min((r[2] for r in ok), default=float("nan")))
        both = [p for p in pairs if all(all(r[0] for r in R[(p, pl, s)]) and R[(p, pl, s)] for s in ("base", "new"))]
        med = {s: np.median([np.median([r[1] for r in R[(p, pl, s)]]) for p in both]) if both else float("nan") for s in ("base", "new")}
        print(f"| {sc} | {pl} | {cell['base'][0]} | {cell['new'][0]} | {cell['base'][1]} / {cell['new'][1]} | "
              f"{cell['base'][2]:.2f} / {cell['new'][2]:.2f} | {med['base']:.0f} / {med['new']:.0f} ({len(both)} pairs) |")
