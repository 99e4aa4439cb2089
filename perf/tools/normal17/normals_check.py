"""Map normals against the exact scene (perf/RESULTS.md section 78).
  normals_check.py SCENE.json MAP.map [t_s] [--near M]
The true normal of a map point is the gradient of the exact signed distance (user16/scene.py, central
differences of 1 mm) at the point; points farther than --near (default 1.5 cm) from the scene, within 1 cm of
an edge/corner (where the gradient turns) and static objects only. Reports the angle error percentiles, the
count pointing into the surface (n . grad < 0) and without a normal, overall and for the table top."""
import os, struct, sys
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "user16"))
import scene
from scene import load, is_static, object_Rt

_object_sdf = scene.object_sdf


def signed_object_sdf(o, P, t=0.0):
    """scene.object_sdf with planes signed (+z local is their free side, as the floor's): unsigned, the
    gradient of the points a noise step below the floor would point down."""
    d = _object_sdf(o, P, t)
    if o["type"] != "plane": return d
    R, c = object_Rt(o, t)
    return np.where(((P - c) @ R)[:, 2] < 0, -d, d)


def sdf(sc, P, t=0.0, only=None):
    return scene.sdf(sc, P, t, only, object_fn=signed_object_sdf)


def load_map(f):
    b = open(f, 'rb').read(); L = struct.unpack_from('<Q', b, 16)[0]; N = struct.unpack_from('<Q', b, 24 + L)[0]
    P = np.frombuffer(b, dtype='<f8', count=3 * N, offset=32 + L).reshape(N, 3).copy()
    Nn = np.frombuffer(b, dtype='<f4', count=3 * N, offset=32 + L + 24 * N).reshape(N, 3).astype(float)
    return P, Nn


def main():
    args = [a for a in sys.argv[1:] if not a.startswith('--')]
    near = float(sys.argv[sys.argv.index('--near') + 1]) if '--near' in sys.argv else 0.015
    if '--near' in sys.argv: args.remove(sys.argv[sys.argv.index('--near') + 1])
    sc = load(args[0]); P, N = load_map(args[1])
    t = float(args[2]) if len(args) > 2 else (sc.get("frames", 60) - 1) * sc.get("dt_s", 1 / 30)
    st = lambda X: sdf(sc, X, t, only=is_static)
    D = st(P)
    h = 1e-3
    G = np.stack([(st(P + h * e) - st(P - h * e)) / (2 * h) for e in np.eye(3)], 1)
    g = np.linalg.norm(G, axis=1)
    # Edges and corners: the gradient 1 cm off the point differs (the nearest feature changes).
    G2 = np.stack([(st(P + 0.01 * G + h * e) - st(P + 0.01 * G - h * e)) / (2 * h) for e in np.eye(3)], 1)
    smooth = np.sum(G * G2, 1) > 0.99
    m = (np.abs(D) < near) & (g > 0.9) & smooth
    G = G / np.maximum(g, 1e-12)[:, None]


    def report(name, sel):
        n = N[sel]; gg = G[sel]; z = np.linalg.norm(n, axis=1) < 0.5
        c = np.sum(n * gg, 1)[~z]
        ang = np.degrees(np.arccos(np.clip(c, -1, 1)))
        if len(ang) == 0: print(name, 'no points'); return
        p = np.percentile(ang, [50, 90, 99])
        print(f"{name}: {sel.sum()} points, no normal {z.sum()}, into the surface {np.sum(c < 0)}; angle error median {p[0]:.1f} "
              f"p90 {p[1]:.1f} p99 {p[2]:.1f} deg; > 30 deg {np.sum(ang > 30)}, > 60 deg {np.sum(ang > 60)}")


    report('all smooth surface points', m)
    top = m & (np.abs(P[:, 2] - 0.75) < 0.015) & (np.abs(P[:, 0]) < 0.4) & (np.abs(P[:, 1]) < 0.4) & (G[:, 2] > 0.9)
    report('table top (|x|,|y| < 0.4, section 73)', top)


if __name__ == "__main__":
    main()
