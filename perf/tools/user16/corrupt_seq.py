"""Makes a simulated sequence look like real depth: pose error and mixed (flying) pixels.
  corrupt_seq.py SEQ_IN SEQ_OUT [--bias-m B] [--bias-deg A] [--sigma-m S] [--sigma-deg D] [--mixed F] [--seed N]
Per camera: a constant calibration error (translation |B| m, rotation A deg, random direction) and per-frame white
error (S m, D deg per axis) applied to poses.txt (T_W_C is right-multiplied, so the error is in the camera frame).
--mixed F: a fraction F of the pixels at a depth edge (a 4-neighbour differs by > 5 cm) takes a random mix
t z_near + (1-t) z_far, t ~ U(0.1, 0.9): the flying pixels of a real ToF/stereo sensor. Depth PNGs are rewritten."""
import argparse, math, os, shutil, sys
import numpy as np
from PIL import Image
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene import quat_R, R_quat

ap = argparse.ArgumentParser()
ap.add_argument("src"); ap.add_argument("dst")
for k in ("bias-m", "bias-deg", "sigma-m", "sigma-deg", "mixed"): ap.add_argument("--" + k, type=float, default=0.0)
ap.add_argument("--seed", type=int, default=1)
a = ap.parse_args()
rng = np.random.default_rng(a.seed)
if os.path.exists(a.dst): shutil.rmtree(a.dst)
shutil.copytree(a.src, a.dst)
cams = sorted(d for d in os.listdir(a.dst) if d.startswith("cam")) or [""]


def rot(v_rad):
    th = np.linalg.norm(v_rad)
    if th == 0: return np.eye(3)
    k = v_rad / th; K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def unit(): v = rng.normal(size=3); return v / np.linalg.norm(v)


for c in cams:
    d = os.path.join(a.dst, c)
    bt, bR = a.bias_m * unit(), rot(math.radians(a.bias_deg) * unit())
    out = []
    for line in open(os.path.join(d, "poses.txt")):
        if line.startswith("#") or not line.strip(): out.append(line); continue
        f = line.split(); ts = f[0]; t = np.array(f[1:4], np.float64); q = [float(x) for x in f[4:8]]
        R = quat_R(q)
        E_R = bR @ rot(np.radians(a.sigma_deg) * rng.normal(size=3)); E_t = bt + a.sigma_m * rng.normal(size=3)
        R2, t2 = R @ E_R, t + R @ E_t
        q2 = R_quat(R2)
        out.append("%s %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n" % (ts, *t2, *q2))
    open(os.path.join(d, "poses.txt"), "w").writelines(out)
    if a.mixed > 0:
        dd = os.path.join(d, "depth"); n_mixed = 0
        for fn in sorted(os.listdir(dd)):
            z = np.array(Image.open(os.path.join(dd, fn))).astype(np.int64)
            zf = z.astype(float)
            best = np.zeros_like(zf); far = np.zeros_like(zf)
            for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
                nb = np.roll(np.roll(zf, dy, 0), dx, 1)
                jump = (np.abs(nb - zf) > 50) & (z > 0) & (nb > 0)
                take = jump & (best == 0)
                best[take] = 1; far[take] = nb[take]
            pick = (best > 0) & (rng.random(z.shape) < a.mixed)
            t = rng.uniform(0.1, 0.9, z.shape)
            z2 = z.copy(); z2[pick] = np.round(t[pick] * zf[pick] + (1 - t[pick]) * far[pick]).astype(np.int64)
            n_mixed += int(pick.sum())
            Image.fromarray(z2.astype(np.uint16)).save(os.path.join(dd, fn))
        print(f"{c or 'cam'}: {n_mixed} mixed pixels")
print("wrote", a.dst)
