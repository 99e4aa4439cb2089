"""sphere_probe.py SCENE.json MAP ROBOT BASE Q SPHERE: one sphere of a configuration: centre, radius, the exact distance to
the nearest static objects, the map's answer at the centre and along the way to the map surface (every 1 cm), via `idmp query`."""
import os, subprocess, sys
import numpy as np
sys.path.insert(0, os.environ.get("IDMP_PY", "build/python")); import idmp
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "user16"))
from scene import load, object_sdf, is_static
sc, mp, rb, base, q, s = load(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5], int(sys.argv[6])
S = idmp.plan.Robot(rb, tuple(float(v) for v in base.split(","))).spheres(np.array([float(v) for v in q.split(",")]))
c, r = S[s, :3], S[s, 3]
near = sorted((float(object_sdf(o, c[None], 0)[0]), o["name"]) for o in sc["objects"] if is_static(o))[:3]
print(f"sphere {s}: centre {np.round(c, 3)} r {r:.3f}; exact: " + ", ".join(f"{n} {d*100:.1f} cm" for d, n in near))
def ask(P):
    np.savetxt("/tmp/_probe_q.csv", P, delimiter=",", header="x,y,z", comments="")
    subprocess.run([os.environ.get("IDMP", "build/bin/idmp"), "query", mp, "--queries", "/tmp/_probe_q.csv", "--out", "/tmp/_probe_a.csv"], stderr=subprocess.DEVNULL, check=True)
    return np.genfromtxt("/tmp/_probe_a.csv", delimiter=",", names=True, ndmin=1)
a = ask(c[None]); g = np.array([a["gx"][0], a["gy"][0], a["gz"][0]]); d = a["distance"][0]
steps = np.arange(0, d, 0.01); P = c - np.outer(steps, g / np.linalg.norm(g)); b = ask(P)
print(f"map at centre: distance {d*100:.1f} cm, signed {a['signed_distance'][0]*100:.1f} cm, gradient {np.round(g, 2)}")
print("towards the map surface (step cm: signed cm): " + " ".join(f"{k}:{v*100:.1f}" for k, v in zip(range(len(P)), b["signed_distance"])))
