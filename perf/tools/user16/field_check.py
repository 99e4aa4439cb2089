"""Field error near the thin parts of a scenario, through `idmp query` answers.
  field_check.py queries SCENE.json Q.csv [N_PER_PART]     writes queries 1.5-25 cm from every thin part
  field_check.py check SCENE.json ANSWERS.csv              error by band against the exact static distance
Thin part: a capsule of radius <= 1 cm or a box with a half extent <= 1 cm. Queries inside any object are skipped.
Error = answer distance - exact unsigned distance to the nearest static object; negative = the safe side."""
import os, sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene import load, sdf, object_Rt, is_static

mode, sc = sys.argv[1], load(sys.argv[2])


def thin(o):
    if o["type"] == "capsule": return o.get("radius_m", 0.05) <= 0.01
    if o["type"] == "box": return min(o["half_extents_m"]) <= 0.01
    return False


if mode == "queries":
    n = int(sys.argv[4]) if len(sys.argv) > 4 else 400
    rng = np.random.default_rng(3); Q = []
    for o in sc["objects"]:
        if not (thin(o) and is_static(o)): continue
        R, c = object_Rt(o, 0.0)
        if o["type"] == "capsule":
            h, r = o.get("half_length_m", 0.1), o.get("radius_m", 0.05)
            z = rng.uniform(-h, h, n); a = rng.uniform(0, 2 * np.pi, n); d = r + rng.uniform(0.015, 0.25, n)
            L = np.stack([d * np.cos(a), d * np.sin(a), z], 1)
        else:
            he = np.array(o["half_extents_m"]); L = rng.uniform(-1, 1, (n, 3)) * (he + 0.25)
        Q.append(L @ R.T + c)
    Q = np.concatenate(Q)
    s = sdf(sc, Q, only=is_static)
    Q = Q[s > 0.015]
    np.savetxt(sys.argv[3], Q, delimiter=",", header="x,y,z", comments="", fmt="%.6f")
    print(len(Q), "queries")
else:
    A = np.genfromtxt(sys.argv[3], delimiter=",", names=True)
    P = np.stack([A["x"], A["y"], A["z"]], 1)
    T = sdf(sc, P, only=is_static)
    E = A["distance"] - T
    g = np.sqrt(A["gx"] ** 2 + A["gy"] ** 2 + A["gz"] ** 2)
    for lo, hi in [(0.015, 0.05), (0.05, 0.1), (0.1, 0.25), (0.25, 1.0)]:
        m = (T >= lo) & (T < hi) & np.isfinite(A["distance"])
        if m.sum():
            print(f"band {lo:.3f}-{hi:.2f} m: n={m.sum():5d} mean|e|={np.mean(np.abs(E[m]))*100:.2f} cm  p95={np.percentile(np.abs(E[m]),95)*100:.2f}"
                  f"  max over={np.max(E[m])*100:+.2f}  max under={np.min(E[m])*100:+.2f} cm  bias={np.mean(E[m])*100:+.2f} cm")
    print(f"|g| max {g.max():.3f}, |g| outside 0.8-1.2: {np.sum((g < 0.8) | (g > 1.2))}; nonfinite {np.sum(~np.isfinite(A['distance']))}"
          f"; over-estimates > 1 cm: {np.sum(E > 0.01)}  > 2 cm: {np.sum(E > 0.02)}")
    if "observed" in A.dtype.names:
        o = A["observed"] > 0
        print(f"observed {o.sum()} of {len(o)}; over-estimates > 2 cm where observed: {np.sum(o & (E > 0.02))}, max {np.max(E[o], initial=-1)*100:+.2f} cm;"
              f" where unobserved: {np.sum(~o & (E > 0.02))}")
