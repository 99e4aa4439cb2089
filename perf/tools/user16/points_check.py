"""Training points (--save-points PLY) against the exact scene: per object, ghosts, and for a set of answers the
field against the nearest training point.
  points_check.py SCENE.json POINTS.ply [ANSWERS.csv] [t_s]
Ghost: a training point more than 3 cm from every object at time t_s (default: the last frame's time)."""
import os, sys
import numpy as np
from scipy.spatial import cKDTree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene import load, sdf, object_sdf, read_ply, is_static

sc = load(sys.argv[1]); P = read_ply(sys.argv[2])
t = float(sys.argv[4]) if len(sys.argv) > 4 else (sc.get("frames", 60) - 1) * sc.get("dt_s", 1 / 30)
D = np.abs(sdf(sc, P, t))
print(f"points {len(P)}; |distance to scene| p50 {np.median(D)*100:.2f} p99 {np.percentile(D,99)*100:.2f} max {D.max()*100:.1f} cm;"
      f" ghosts > 3 cm: {np.sum(D > 0.03)}, > 10 cm: {np.sum(D > 0.10)}")
per = {o.get("name", str(i)): int(np.sum(np.abs(object_sdf(o, P, t)) < 0.015)) for i, o in enumerate(sc["objects"])}
print("points within 1.5 cm:", per)
if len(sys.argv) > 3:
    A = np.genfromtxt(sys.argv[3], delimiter=",", names=True)
    Q = np.stack([A["x"], A["y"], A["z"]], 1)
    T = sdf(sc, Q, only=is_static)
    nn = cKDTree(P - P.mean(0)).query(Q - P.mean(0))[0]
    E = A["distance"] - T
    bad = E > 0.02
    print(f"answers {len(Q)}: field over exact by > 2 cm: {bad.sum()}; of these, nearest training point also > exact + 2 cm: "
          f"{np.sum(bad & (nn - T > 0.02))}")
    if bad.any():
        names = [o.get("name") for o in sc["objects"]]
        S = np.stack([np.abs(object_sdf(o, Q[bad], t)) for o in sc["objects"]], 1)
        near = np.argmin(S, 1)
        print("  nearest object of those:", {names[k]: int(np.sum(near == k)) for k in set(near)})
        i = np.argmax(E)
        print(f"  worst: {Q[i]} exact {T[i]*100:.1f} field {A['distance'][i]*100:.1f} nearest point {nn[i]*100:.1f} cm")
