"""shift_scene.py IN.json OUT.json dx,dy,dz: the same scenario moved by (dx, dy, dz) (objects, cameras, keyframes),
to compare a far-from-origin cell with the same cell at the origin."""
import json, sys
sc = json.load(open(sys.argv[1])); d = [float(v) for v in sys.argv[3].split(",")]


def mv(p): return [p[i] + d[i] for i in range(3)]


def pose(p):
    if "position" in p: p["position"] = mv(p["position"])


def motion(m):
    if "pose" in m: pose(m["pose"])
    for k in m.get("keyframes", []): pose(k["pose"])


for o in sc["objects"] + sc["cameras"]:
    if "pose" in o: pose(o["pose"])
    if "motion" in o: motion(o["motion"])
    if "look_at" in o: o["look_at"]["eye"] = mv(o["look_at"]["eye"]); o["look_at"]["target"] = mv(o["look_at"]["target"])
json.dump(sc, open(sys.argv[2], "w"), indent=1)
