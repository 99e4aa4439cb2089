"""Writes the session-19 user scenarios into perf/scenarios/ (RESULTS section 86):
  rack_cell_ur5.json      UR5 on a table in a cluttered cell: wall 30 cm behind the base, a rack (1.5 cm uprights and rungs),
                          a wire mesh (0.8 cm wires, 10 cm pitch), 0.8-1.2 cm poles; a tote slides across the table and
                          leaves; three cameras (two fixed, one moving), 5 % dropout
  rack_cell_50km_ur5.json the same cell moved to (30000, 40000, -1500): 50 km out, z = -1.5 km
  open_out_panda.json     Panda at a table's edge, the cameras look out over the table into open space (no floor, no walls
                          in range: most pixels no return); a 1 cm pole, a 1.2 cm bar, a box (dark_patch.py blanks a patch)
Usage: python3 perf/tools/user19/gen_scenes.py [OUTDIR]   (default perf/scenarios)"""
import json, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "user16"))
from scene import R_quat
import numpy as np

OUT = sys.argv[1] if len(sys.argv) > 1 else "perf/scenarios"
FAR = [30000.0, 40000.0, -1500.0]


def look_quat(eye, target, up=(0, 0, 1)):
    z = np.array(target, float) - np.array(eye, float); z /= np.linalg.norm(z)
    x = np.cross(z, up); x /= np.linalg.norm(x)
    return R_quat(np.stack([x, np.cross(z, x), z], 1))


def sh(p, o): return [p[i] + o[i] for i in range(3)]
def pose(p, o=(0, 0, 0), rpy=None): return dict({"position": sh(p, o)}, **({"rpy_deg": rpy} if rpy else {}))
def cap(name, r, h, p, o, rpy=None): return {"name": name, "type": "capsule", "radius_m": r, "half_length_m": h, "pose": pose(p, o, rpy)}
def box(name, he, p, o): return {"name": name, "type": "box", "half_extents_m": he, "pose": pose(p, o)}


def noise(seed, drop=0.05): return {"noise_sigma_m": 0.001, "noise_sigma_per_m2": 0.0015, "dropout_prob": drop, "seed": seed}


def rack(o=(0, 0, 0), name="rack_cell_ur5"):
    objs = [{"name": "floor", "type": "plane", "half_x_m": 2.0, "half_y_m": 2.0, "pose": pose([0, 0, 0], o)},
            box("table", [0.55, 0.7, 0.02], [0.25, 0, 0.76], o),
            box("wall", [0.01, 1.2, 1.0], [-0.31, 0, 1.0], o)]           # 30 cm behind the base (x = -0.30 face)
    for k, y in enumerate([-0.45, 0.45]):                                  # rack at the far end: 1.5 cm uprights
        objs.append(cap(f"rack_up{k}", 0.0075, 0.35, [0.72, y, 1.13], o))
    for k, z in enumerate([0.98, 1.18, 1.38]):                             # 1.5 cm rungs across
        objs.append(cap(f"rack_rung{k}", 0.0075, 0.45, [0.72, 0, z], o, [90, 0, 0]))
    for k, y in enumerate(np.arange(-0.65, -0.24, 0.1)):                   # wire mesh on the right side, 0.8 cm wires
        objs.append(cap(f"mesh_v{k}", 0.004, 0.25, [0.25, round(y, 3), 1.05], o))
    for k, z in enumerate([0.85, 0.95, 1.05, 1.15, 1.25]):
        objs.append(cap(f"mesh_h{k}", 0.004, 0.2, [0.25, -0.45, z], o, [90, 0, 0]))
    objs += [cap("pole0", 0.005, 0.3, [0.45, 0.3, 1.08], o), cap("pole1", 0.006, 0.3, [0.2, 0.45, 1.08], o),
             cap("bar", 0.004, 0.25, [0.45, 0.05, 1.28], o, [0, 90, 0])]   # 1.0 / 1.2 cm poles, 0.8 cm bar overhead
    kf = [{"t_s": t, "pose": {"position": sh(p, o)}} for t, p in
          [(0.0, [0.5, 2.6, 0.84]), (0.4, [0.5, 0.15, 0.84]), (0.8, [0.5, 0.15, 0.84]), (1.3, [0.5, -2.6, 0.84])]]
    objs.append({"name": "tote", "type": "box", "half_extents_m": [0.08, 0.06, 0.06],
                 "motion": {"type": "keyframes", "interpolation": "linear", "keyframes": kf}})
    tgt = [0.4, 0, 1.0]
    c0 = dict(name="left", look_at={"eye": sh([-0.2, 1.1, 1.8], o), "target": sh(tgt, o)}, **noise(41))
    c1 = dict(name="right", look_at={"eye": sh([0.1, -1.2, 1.7], o), "target": sh(tgt, o)}, **noise(42))
    eyes = [[1.5, -0.8, 1.6], [1.7, 0.0, 1.4], [1.5, 0.8, 1.7]]
    mo = {"type": "keyframes", "interpolation": "linear", "keyframes": [
        {"t_s": k * 39 / 30.0 / 2, "pose": {"position": sh(e, o), "quaternion_xyzw": look_quat(e, tgt)}} for k, e in enumerate(eyes)]}
    c2 = dict(name="moving", motion=mo, **noise(43))
    return {"name": name, "frames": 40, "cameras": [c0, c1, c2], "objects": objs}


def open_out():
    o = (0, 0, 0)
    objs = [box("table", [0.5, 0.6, 0.02], [0.35, 0, 0.73], o), box("box", [0.08, 0.1, 0.06], [0.6, -0.25, 0.81], o),
            cap("pole", 0.005, 0.25, [0.55, 0.25, 0.99], o), cap("bar", 0.006, 0.2, [0.75, 0.0, 0.95], o, [90, 0, 0])]
    tgt = [1.2, 0, 0.85]                                                  # out over the table's far edge: open space beyond
    c0 = dict(name="behind", look_at={"eye": [-0.5, 0.1, 1.5], "target": tgt}, depth_max_m=4.0, **noise(51, 0.02))
    eyes = [[-0.3, -0.7, 1.4], [-0.4, 0.0, 1.6], [-0.3, 0.7, 1.4]]
    mo = {"type": "keyframes", "interpolation": "linear", "keyframes": [
        {"t_s": k * 29 / 30.0 / 2, "pose": {"position": e, "quaternion_xyzw": look_quat(e, tgt)}} for k, e in enumerate(eyes)]}
    c1 = dict(name="moving", motion=mo, depth_max_m=4.0, **noise(52, 0.02))
    return {"name": "open_out_panda", "frames": 30, "cameras": [c0, c1], "objects": objs}


for sc in (rack(), rack(FAR, "rack_cell_50km_ur5"), open_out()):
    with open(os.path.join(OUT, sc["name"] + ".json"), "w") as f: json.dump(sc, f, indent=1)
    print("wrote", os.path.join(OUT, sc["name"] + ".json"))
