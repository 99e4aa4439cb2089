"""Writes the three session-16 user scenarios into perf/scenarios/ (RESULTS section 73):
  shelf_bars_ur5.json        shelf unit with 1.2-2 cm bars/uprights, UR5 on the table reaching between shelves
  far_cell_10km_panda.json   Panda on a pedestal beside a table with a 1 cm-walled bin, a gate of 2 cm bars and a
                             hanging 1 cm cable, 10 km from the origin, two cameras (one fixed, one moving)
  person_arm_open.json       a person's arm (capsules + box) enters over a table from open background (no return
                             beyond), holds and leaves; fixed camera plus a second fixed camera
Usage: python3 perf/tools/user16/gen_scenes.py [OUTDIR]   (default perf/scenarios)"""
import json, math, os, sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene import R_quat

OUT = sys.argv[1] if len(sys.argv) > 1 else "perf/scenarios"
FAR = [6000.0, -8000.0, 35.0]  # |(6000, -8000)| = 10 km


def look_quat(eye, target, up=(0, 0, 1)):
    z = np.array(target, float) - np.array(eye, float); z /= np.linalg.norm(z)
    x = np.cross(z, up); x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return R_quat(np.stack([x, y, z], 1))


def shift(p, o): return [p[i] + o[i] for i in range(3)]


def pose(p, o=(0, 0, 0), rpy=None):
    d = {"position": shift(p, o)}
    if rpy is not None: d["rpy_deg"] = rpy
    return d


def orbit(eyes, target, frames, o=(0, 0, 0)):
    n = len(eyes)
    return {"type": "keyframes", "interpolation": "linear", "keyframes": [
        {"t_s": k * (frames - 1) / 30.0 / (n - 1), "pose": {"position": shift(e, o), "quaternion_xyzw": look_quat(e, target)}}
        for k, e in enumerate(eyes)]}


def shelf():
    objs = [{"name": "floor", "type": "plane", "half_x_m": 2.5, "half_y_m": 2.5},
            {"name": "table", "type": "box", "half_extents_m": [0.75, 0.6, 0.02], "pose": pose([0.2, 0, 0.73])}]
    for k, z in enumerate([0.97, 1.27, 1.57]):  # 1.8 cm boards, 30 cm compartments above the table
        objs.append({"name": f"board{k}", "type": "box", "half_extents_m": [0.15, 0.4, 0.009], "pose": pose([0.62, 0, z])})
    for k, (x, y) in enumerate([(0.47, -0.4), (0.47, 0.4), (0.77, -0.4), (0.77, 0.4)]):  # 2 cm uprights
        objs.append({"name": f"upright{k}", "type": "capsule", "radius_m": 0.01, "half_length_m": 0.42, "pose": pose([x, y, 1.17])})
    for k, z in enumerate([0.87, 1.13, 1.43]):  # 1.2 cm guard bars across the front, 12-16 cm above each board
        objs.append({"name": f"guard{k}", "type": "capsule", "radius_m": 0.006, "half_length_m": 0.4,
                     "pose": pose([0.47, 0, z], rpy=[90, 0, 0])})
    objs.append({"name": "divider", "type": "capsule", "radius_m": 0.0075, "half_length_m": 0.41, "pose": pose([0.47, 0.0, 1.17])})
    objs.append({"name": "table_pole", "type": "capsule", "radius_m": 0.008, "half_length_m": 0.3, "pose": pose([0.12, -0.38, 1.05])})
    eyes = [[-0.9, -0.9, 1.6], [-1.1, -0.3, 1.45], [-1.1, 0.3, 1.45], [-0.9, 0.9, 1.6], [-0.3, 1.2, 1.8]]
    cam = {"name": "orbit", "motion": orbit(eyes, [0.5, 0, 1.1], 40), "noise_sigma_m": 0.001, "noise_sigma_per_m2": 0.0015,
           "dropout_prob": 0.02, "seed": 11}
    return {"name": "shelf_bars_ur5", "frames": 40, "cameras": [cam], "objects": objs}


def far():
    o = FAR
    objs = [{"name": "floor", "type": "plane", "half_x_m": 2.0, "half_y_m": 2.0, "pose": pose([0, 0, 0], o)},
            {"name": "pedestal", "type": "box", "half_extents_m": [0.12, 0.12, 0.35], "pose": pose([0, 0, 0.35], o)},
            {"name": "table", "type": "box", "half_extents_m": [0.35, 0.6, 0.02], "pose": pose([0.62, 0, 0.70], o)}]
    # bin with 1 cm walls on the table, 16 cm tall
    bx, by, bz = 0.55, 0.25, 0.80
    for k, (c, h) in enumerate([([bx - 0.12, by, bz], [0.005, 0.15, 0.08]), ([bx + 0.12, by, bz], [0.005, 0.15, 0.08]),
                                ([bx, by - 0.15, bz], [0.12, 0.005, 0.08]), ([bx, by + 0.15, bz], [0.12, 0.005, 0.08])]):
        objs.append({"name": f"bin_wall{k}", "type": "box", "half_extents_m": h, "pose": pose(c, o)})
    objs += [{"name": "gate_post0", "type": "capsule", "radius_m": 0.01, "half_length_m": 0.2, "pose": pose([0.45, -0.32, 0.92], o)},
             {"name": "gate_post1", "type": "capsule", "radius_m": 0.01, "half_length_m": 0.2, "pose": pose([0.80, -0.32, 0.92], o)},
             {"name": "gate_bar", "type": "capsule", "radius_m": 0.008, "half_length_m": 0.175, "pose": pose([0.625, -0.32, 1.12], o, [0, 90, 0])},
             {"name": "cable", "type": "capsule", "radius_m": 0.005, "half_length_m": 0.35, "pose": pose([0.38, 0.02, 1.30], o)}]
    c0 = {"name": "fixed", "look_at": {"eye": shift([-0.7, -1.3, 1.7], o), "target": shift([0.55, 0, 0.85], o)},
          "noise_sigma_m": 0.0015, "noise_sigma_per_m2": 0.002, "dropout_prob": 0.03, "seed": 21}
    eyes = [[1.7, -0.9, 1.5], [1.9, 0.0, 1.3], [1.6, 0.9, 1.6]]
    c1 = {"name": "moving", "motion": orbit(eyes, [0.55, 0, 0.85], 40, o), "noise_sigma_m": 0.0015, "noise_sigma_per_m2": 0.002,
          "dropout_prob": 0.03, "seed": 22}
    return {"name": "far_cell_10km_panda", "frames": 40, "cameras": [c0, c1], "objects": objs}


def person():
    objs = [{"name": "floor", "type": "plane", "half_x_m": 1.1, "half_y_m": 1.1},
            {"name": "table", "type": "box", "half_extents_m": [0.6, 0.45, 0.02], "pose": pose([0.25, 0, 0.73])},
            {"name": "box", "type": "box", "half_extents_m": [0.06, 0.1, 0.08], "pose": pose([0.45, -0.25, 0.83])},
            {"name": "post", "type": "capsule", "radius_m": 0.01, "half_length_m": 0.3, "pose": pose([0.55, 0.3, 1.05])}]
    # the arm: upper arm + forearm + hand, rigid, entering from +x beyond the cameras' range and leaving again
    parts = [("upper_arm", {"type": "capsule", "radius_m": 0.05, "half_length_m": 0.14}, [0.40, 0, 0.03], [0, 80, 0]),
             ("forearm", {"type": "capsule", "radius_m": 0.04, "half_length_m": 0.13}, [0.13, 0, 0.0], [0, 90, 0]),
             ("hand", {"type": "box", "half_extents_m": [0.07, 0.045, 0.015]}, [-0.06, 0, 0.0], [0, 0, 0])]
    path = [(0.0, [2.9, 0.3, 1.35]), (0.5, [0.45, 0.05, 1.0]), (1.0, [0.45, 0.05, 1.0]), (1.5, [2.9, -0.2, 1.3])]
    for name, shape, rel, rpy in parts:
        kf = [{"t_s": t, "pose": {"position": [p[0] + rel[0], p[1] + rel[1], p[2] + rel[2]], "rpy_deg": rpy}} for t, p in path]
        objs.append(dict(name=name, **shape, motion={"type": "keyframes", "interpolation": "linear", "keyframes": kf}))
    c0 = {"name": "front", "look_at": {"eye": [-0.9, -0.2, 1.55], "target": [0.6, 0, 0.9]}, "depth_max_m": 3.0,
          "noise_sigma_m": 0.001, "noise_sigma_per_m2": 0.0015, "dropout_prob": 0.01, "seed": 31}
    c1 = {"name": "side", "look_at": {"eye": [0.3, -1.4, 1.7], "target": [0.35, 0.2, 0.85]}, "depth_max_m": 3.0,
          "noise_sigma_m": 0.001, "noise_sigma_per_m2": 0.0015, "dropout_prob": 0.01, "seed": 32}
    return {"name": "person_arm_open", "frames": 60, "cameras": [c0, c1], "objects": objs}


for sc in (shelf(), far(), person()):
    with open(os.path.join(OUT, sc["name"] + ".json"), "w") as f: json.dump(sc, f, indent=1)
    print("wrote", os.path.join(OUT, sc["name"] + ".json"))
