"""True clearance of an `idmp plan` result against the exact scene.
  IDMP_PY=build/python plan_check.py SCENE.json PLANDIR ROBOT x,y,z[,r,p,y] [--dynamic]
Re-samples trajectory.csv (joint-linear, <= 0.01 rad per step) through the robot model, takes the signed distance of
every checked sphere to the static objects (and with --dynamic to the moving ones at each waypoint's t).
Prints one line: label success planning_ms reported true_min_clearance(cm) waypoints reason."""
import json, os, sys
import numpy as np
sys.path.insert(0, os.environ.get("IDMP_PY", "build/python")); import idmp
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene import load, sdf, is_static

sc = load(sys.argv[1]); d = sys.argv[2]; dyn = "--dynamic" in sys.argv
rob = idmp.plan.Robot(sys.argv[3], tuple(float(v) for v in sys.argv[4].split(",")))
js = json.load(open(d + "/summary.json")); chk = np.array(js["checked_spheres"])
T = np.genfromtxt(d + "/trajectory.csv", delimiter=",", skip_header=1, ndmin=2)
t, Q = T[:, 0], T[:, 1:]
worst = np.inf
for i in range(len(Q)):
    seg = [Q[i]] if i == 0 else [Q[i - 1] + s * (Q[i] - Q[i - 1]) for s in
                                  np.linspace(0, 1, int(np.ceil(np.abs(Q[i] - Q[i - 1]).max() / 0.01)) + 1)[1:]]
    if not seg: seg = [Q[i]]  # a repeated waypoint (the arm held still)
    S = rob.spheres(np.array(seg)).reshape(len(seg), -1, 4)[:, chk]
    P, R = S[..., :3].reshape(-1, 3), S[..., 3].reshape(-1)
    c = sdf(sc, P, only=None if dyn else is_static, t=t[i]) - R
    worst = min(worst, c.min())
flag = "" if not js["success"] else ("  **FALSE SUCCESS**" if worst <= 0 else "")
print(f"success={int(js['success'])} ms={js['planning_ms']:.0f} reported={js['min_clearance_m']*100:.2f}cm true={worst*100:.2f}cm"
      f" wp={len(Q)}{flag} {js.get('reason', '')}")
