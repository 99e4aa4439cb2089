"""seen_through.py SCENE.json POINTS.ply SEQ [FIRST_FRAME]: for the ghosts (> 10 cm from every object at the last frame),
how many were seen through (a camera's depth at the point's pixel > its depth + 5 cm) in at least 2 frames from
FIRST_FRAME on (default: the last 10): those the map had the evidence to remove."""
import json, os, sys
import numpy as np
from PIL import Image
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "user16"))
from scene import load, sdf, read_ply, quat_R
sc = load(sys.argv[1]); P = read_ply(sys.argv[2]); seq = sys.argv[3]
T = (sc.get("frames", 60) - 1) * sc.get("dt_s", 1 / 30)
g = P[np.abs(sdf(sc, P, T)) > 0.10]
cams = sorted(d for d in os.listdir(seq) if d.startswith("cam")) or [""]
n = sc.get("frames", 60); f0 = int(sys.argv[4]) if len(sys.argv) > 4 else n - 10
seen = np.zeros(len(g), int)
for c in cams:
    d = os.path.join(seq, c); K = json.load(open(d + "/intrinsics.json")); M = np.array(K["intrinsic_matrix"]).reshape(3, 3).T
    poses = [l.split() for l in open(d + "/poses.txt") if l.strip() and not l.startswith("#")]
    for f in range(f0, n):
        v = np.array(poses[f][1:], float); R = quat_R(v[3:]); t = v[:3]
        pc = (g - t) @ R; z = pc[:, 2]
        u = np.round(M[0, 0] * pc[:, 0] / np.maximum(z, 1e-9) + M[0, 2]).astype(int); w = np.round(M[1, 1] * pc[:, 1] / np.maximum(z, 1e-9) + M[1, 2]).astype(int)
        ok = (z > 0.1) & (u >= 0) & (u < K["width"]) & (w >= 0) & (w < K["height"])
        D = np.array(Image.open(f"{d}/depth/{f:06d}.png")).astype(float) / K.get("depth_scale", 1000)
        zz = np.zeros(len(g)); zz[ok] = D[w[ok], u[ok]]
        seen += ok & (zz > z + 0.05)
print(f"ghosts > 10 cm: {len(g)}; seen through in >= 2 of frames {f0}-{n-1} (any camera): {np.sum(seen >= 2)}")
