"""Exact geometry of a scenario JSON (docs/scenario-format.md) for checks through the contract.

sdf(sc, P, t): signed distance (m) of world points P (N,3) to the union of the scenario's objects at time t:
negative inside a solid (box, sphere, capsule); planes are two-sided and thin (never negative).
Supports pose {position, quaternion_xyzw | rpy_deg}, motion static / constant_velocity / keyframes (linear, step).
Meshes are not supported (raises)."""
import json, math, sys
import numpy as np


def quat_R(q):
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w); x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rpy_R(r, p, y):
    r, p, y = np.radians([r, p, y])
    Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    Rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def pose_Rt(pose):
    t = np.array(pose.get("position", [0, 0, 0]), float)
    if "quaternion_xyzw" in pose: R = quat_R(pose["quaternion_xyzw"])
    elif "rpy_deg" in pose: R = rpy_R(*pose["rpy_deg"])
    else: R = np.eye(3)
    return R, t


def R_quat(R):
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return [x, y, z, w]


def object_Rt(o, t):
    if "pose" in o: return pose_Rt(o["pose"])
    m = o.get("motion")
    if m is None: return np.eye(3), np.zeros(3)
    if m["type"] == "static": return pose_Rt(m.get("pose", {}))
    if m["type"] == "constant_velocity":
        R0, p0 = pose_Rt(m.get("pose", {}))
        w = np.array(m.get("angular_velocity_W", [0, 0, 0]), float) * t
        th = np.linalg.norm(w)
        if th > 0:
            k = w / th; K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
            Rw = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
        else: Rw = np.eye(3)
        return Rw @ R0, p0 + np.array(m.get("linear_velocity_W", [0, 0, 0]), float) * t
    kf = m["keyframes"]
    if t <= kf[0]["t_s"]: return pose_Rt(kf[0]["pose"])
    if t >= kf[-1]["t_s"]: return pose_Rt(kf[-1]["pose"])
    for a, b in zip(kf, kf[1:]):
        if a["t_s"] <= t <= b["t_s"]:
            Ra, pa = pose_Rt(a["pose"]); Rb, pb = pose_Rt(b["pose"])
            if m.get("interpolation", "linear") == "step": return Ra, pa
            s = (t - a["t_s"]) / (b["t_s"] - a["t_s"])
            qa, qb = np.array(R_quat(Ra)), np.array(R_quat(Rb))
            if qa @ qb < 0: qb = -qb
            q = (1 - s) * qa + s * qb  # nlerp: close enough to slerp for the dense keys used here
            return quat_R(q), (1 - s) * pa + s * pb


def object_sdf(o, P, t=0.0):
    R, c = object_Rt(o, t)
    L = (P - c) @ R  # object coordinates
    ty = o["type"]
    if ty == "box":
        q = np.abs(L) - np.array(o["half_extents_m"], float)
        return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    if ty == "sphere":
        return np.linalg.norm(L, axis=1) - o.get("radius_m", 0.1)
    if ty == "capsule":
        r, h = o.get("radius_m", 0.05), o.get("half_length_m", 0.1)
        z = np.clip(L[:, 2], -h, h)
        return np.linalg.norm(L - np.stack([0 * z, 0 * z, z], 1), axis=1) - r
    if ty == "plane":
        hx, hy = o.get("half_x_m", 1), o.get("half_y_m", 1)
        c2 = np.stack([np.clip(L[:, 0], -hx, hx), np.clip(L[:, 1], -hy, hy), np.zeros(len(L))], 1)
        return np.linalg.norm(L - c2, axis=1)
    raise ValueError("unsupported object type " + ty)


def sdf(sc, P, t=0.0, only=None, object_fn=None):
    """Signed distance to the union; `only` = predicate on the object dict (e.g. static objects only);
    `object_fn` replaces object_sdf (normal17's normals_check signs the planes)."""
    P = np.asarray(P, float).reshape(-1, 3)
    D = np.full(len(P), np.inf)
    f = object_fn or object_sdf
    for o in sc["objects"]:
        if only is None or only(o): D = np.minimum(D, f(o, P, t))
    return D


def is_static(o):
    m = o.get("motion")
    return m is None or m["type"] == "static"


def load(path):
    return json.load(open(path))


def read_ply(f):
    data = open(f, 'rb').read(); i = data.index(b'end_header\n') + 11; hdr = data[:i].decode()
    n = int([l for l in hdr.split('\n') if l.startswith('element vertex')][0].split()[2])
    props = [l.split() for l in hdr.split('\n') if l.startswith('property')]
    dt = np.dtype([(p[2], {'float': '<f4', 'double': '<f8'}[p[1]]) for p in props])
    a = np.frombuffer(data[i:i + n * dt.itemsize], dtype=dt)
    return np.stack([a['x'], a['y'], a['z']], 1).astype(float)
