"""dark_patch.py SEQ_IN SEQ_OUT cx,cy,cz hx,hy,hz: a dark/specular patch that returns nothing. Every pixel whose
back-projected point lies in the axis-aligned box (centre c, half extents h; world frame, the sequence's own poses) is set
to 0 = no return, in every camera and frame."""
import json, os, shutil, sys
import numpy as np
from PIL import Image
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "user16"))
from scene import quat_R
src, dst = sys.argv[1], sys.argv[2]
c, h = (np.array([float(v) for v in a.split(",")]) for a in sys.argv[3:5])
if os.path.exists(dst): shutil.rmtree(dst)
shutil.copytree(src, dst)
for cam in sorted(d for d in os.listdir(dst) if d.startswith("cam")) or [""]:
    d = os.path.join(dst, cam); K = json.load(open(d + "/intrinsics.json")); M = np.array(K["intrinsic_matrix"]).reshape(3, 3).T
    s = K.get("depth_scale", 1000.0); W, H = K["width"], K["height"]
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    poses = [l.split() for l in open(d + "/poses.txt") if l.strip() and not l.startswith("#")]
    n = 0
    for f, p in enumerate(poses):
        fn = f"{d}/depth/{f:06d}.png"; z = np.array(Image.open(fn)).astype(np.int64); zm = z / s
        P = np.stack([(u - M[0, 2]) / M[0, 0] * zm, (v - M[1, 2]) / M[1, 1] * zm, zm], -1).reshape(-1, 3)
        q = np.array(p[1:], float); Pw = P @ quat_R(q[3:]).T + q[:3]
        hit = (np.all(np.abs(Pw - c) <= h, 1) & (z.reshape(-1) > 0)).reshape(H, W)
        z[hit] = 0; n += int(hit.sum())
        Image.fromarray(z.astype(np.uint16)).save(fn)
    print(f"{cam or 'cam'}: {n} pixels blanked")
