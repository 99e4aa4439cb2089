"""Finds joint configurations for start/goal pairs: the tool sphere at a target point, every checked sphere at least
MIN_CLEAR from the exact scene (static objects), by least squares from random restarts.
  IDMP_PY=build/python pick_configs.py SCENE.json ROBOT x,y,z[,r,p,y] MIN_CLEAR tx,ty,tz [tx,ty,tz ...]
Prints one line per target: the configuration (radians), the tool error and the true clearance."""
import os, sys
import numpy as np
from scipy.optimize import least_squares
sys.path.insert(0, os.environ.get("IDMP_PY", "build/python")); import idmp
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene import load, sdf, is_static

sc = load(sys.argv[1]); base = [float(v) for v in sys.argv[3].split(",")]; cmin = float(sys.argv[4])
rob = idmp.plan.Robot(sys.argv[2], tuple(base)); chk = np.array(rob.checked_spheres)
tool = rob.num_spheres - 2 if sys.argv[2] == "ur5" else rob.num_spheres - 1
lo, hi = np.maximum(rob.lower_rad, -np.pi), np.minimum(rob.upper_rad, np.pi)


def clearance(q):
    S = rob.spheres(q); return sdf(sc, S[chk, :3], only=is_static) - S[chk, 3]


def res(q, p):
    S = rob.spheres(q)
    c = sdf(sc, S[chk, :3], only=is_static) - S[chk, 3]
    return np.concatenate([(S[tool, :3] - p) * 10, 5 * np.maximum(0, cmin + 0.005 - c)])


rng = np.random.default_rng(int(os.environ.get("SEED", "1")))
for arg in sys.argv[5:]:
    p = np.array([float(v) for v in arg.split(",")])
    best = None
    for k in range(60):
        q0 = rng.uniform(lo, hi)
        r = least_squares(res, q0, args=(p,), bounds=(lo, hi), max_nfev=300)
        q = r.x; err = np.linalg.norm(rob.spheres(q)[tool, :3] - p); c = clearance(q).min()
        if c >= cmin and err < 0.01 and (best is None or c > best[2]):
            best = (q, err, c)
            if c > cmin + 0.01: break
    if best is None: print(arg, "NOT FOUND"); continue
    print(",".join("%.3f" % v for v in best[0]), f"  # tool at {arg}: error {best[1]*100:.1f} cm, true clearance {best[2]*100:.1f} cm")
