"""Map normals against a local plane fit of the map itself, for real data without ground truth (7-Scenes;
perf/RESULTS.md section 78).
  neighbour_normals.py MAP.map [radius_m=0.06]
Per map point with a normal: the PCA plane of the map points within radius_m (at least 12 of them, clearly
planar: middle eigenvalue > 10 x the smallest). Reports the angle between the point's normal and that plane's
normal (unsigned), and how many point against the mean normal of their neighbours (a sign flip)."""
import os, sys
import numpy as np
from scipy.spatial import cKDTree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from normals_check import load_map  # noqa: E402

P, N = load_map(sys.argv[1]); r = float(sys.argv[2]) if len(sys.argv) > 2 else 0.06
has = np.linalg.norm(N, axis=1) > 0.5
c0 = P.mean(0); tree = cKDTree(P - c0)
nb = tree.query_ball_point(P - c0, r)
ang, flip, used = [], 0, 0
for i, idx in enumerate(nb):
    if not has[i] or len(idx) < 12: continue
    Q = P[idx]; C = np.cov((Q - Q.mean(0)).T); w, V = np.linalg.eigh(C)
    if w[1] < 10 * max(w[0], 1e-12): continue
    used += 1
    ang.append(np.degrees(np.arccos(min(1.0, abs(V[:, 0] @ N[i])))))
    m = N[idx][has[idx]].sum(0)
    flip += (m @ N[i]) < 0
ang = np.array(ang)
print(f"{sys.argv[1]}: {len(P)} points, {has.sum()} with a normal, {used} in planar neighbourhoods (r {r} m): angle to the "
      f"neighbourhood plane median {np.median(ang):.1f} p90 {np.percentile(ang, 90):.1f} deg, > 30 deg {np.mean(ang > 30) * 100:.1f} %, "
      f"against the neighbours' mean normal {flip} ({flip / max(used, 1) * 100:.1f} %)")
