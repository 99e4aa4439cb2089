"""ghosts.py SCENE.json POINTS.ply [MOVER]: ghosts (> 10 cm from every object at the last frame) split into those the
moving object MOVER (default 'tote') passed within 3 cm of at some time (its trail) and the rest, by nearest object."""
import os, sys
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "user16"))
from scene import load, sdf, object_sdf, read_ply
sc = load(sys.argv[1]); P = read_ply(sys.argv[2]); mv = sys.argv[3] if len(sys.argv) > 3 else "tote"
T = (sc.get("frames", 60) - 1) * sc.get("dt_s", 1 / 30)
g = P[np.abs(sdf(sc, P, T)) > 0.10]
o = [x for x in sc["objects"] if x.get("name") == mv][0]
trail = np.min(np.stack([np.abs(object_sdf(o, g, t)) for t in np.linspace(0, T, 80)]), 0) < 0.03
r = g[~trail]
near = np.argmin(np.stack([np.abs(object_sdf(x, r, T)) for x in sc["objects"]], 1), 1) if len(r) else []
cnt = {sc["objects"][k]["name"]: int(np.sum(near == k)) for k in set(near)}
print(f"ghosts > 10 cm: {len(g)}; on the {mv}'s trail: {trail.sum()}; others: {len(r)} {cnt}")
if len(r): print("  others: |d| p50 %.1f cm, max %.1f cm" % (np.median(np.abs(sdf(sc, r, T))) * 100, np.abs(sdf(sc, r, T)).max() * 100))
