"""Map a scene in which the camera sees the robot, with the robot self-filter on, then plan (numpy only).

    PYTHONPATH=build/python python3 examples/python/map_and_plan.py

The depth images are ray-cast here in numpy: a floor, a box, and the UR5 itself (its collision spheres at
each frame's joint state). Mapper.update(..., robot_spheres=robot.spheres(q)) keeps the arm out of the
map, so the plan can start where the arm is. The plan is then checked against the true scene.
"""
import sys

import numpy as np

import idmp

W, H, F = 320, 240, 262.5
K = np.array([[F, 0, (W - 1) / 2], [0, F, (H - 1) / 2], [0, 0, 1.0]])
BOX_LO, BOX_HI = np.array([0.45, 0.35, 0.0]), np.array([0.65, 0.55, 0.3])


def look_at(eye, target, up=(0, 0, 1)):
    """T_W_C of an optical frame (x right, y down, z forward) at eye looking at target."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = eye
    return T


def render(T_W_C, spheres):
    """Optical-axis depth (m) of the floor z = 0, the box and spheres (rows x, y, z, r); 0 = no return."""
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    d = np.stack([(u - K[0, 2]) / F, (v - K[1, 2]) / F, np.ones((H, W))], axis=-1) @ T_W_C[:3, :3].T
    o = T_W_C[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d[..., 2] < 0, -o[2] / d[..., 2], np.inf)  # ray parameter = optical z (d has z_C = 1)
        t0, t1 = (BOX_LO - o) / d, (BOX_HI - o) / d  # slab test
        near = np.minimum(t0, t1).max(axis=-1)
        far = np.maximum(t0, t1).min(axis=-1)
    t = np.minimum(t, np.where((near <= far) & (near > 0), near, np.inf))
    for c, r in spheres:
        oc = o - c
        a, b = np.sum(d * d, axis=-1), d @ oc
        disc = b * b - a * (oc @ oc - r * r)
        ts = np.where(disc >= 0, (-b - np.sqrt(np.maximum(disc, 0))) / a, np.inf)
        t = np.minimum(t, np.where(ts > 0, ts, np.inf))
    return np.where(t < 4.0, t, 0.0).astype(np.float32)


def true_clearance(robot, q):
    """Exact clearance of the checked spheres to the floor and the box, per configuration."""
    c = robot.sphere_centers(np.atleast_2d(q))[:, robot.checked_spheres]
    box = np.linalg.norm(np.maximum(np.maximum(BOX_LO - c, c - BOX_HI), 0), axis=-1)
    return (np.minimum(c[..., 2], box) - robot.radii[robot.checked_spheres]).min(axis=1)


def main():
    robot = idmp.plan.Robot("ur5", base=(0.2, -0.1, 0.0))
    qa = np.array([-0.5, -1.1, 1.3, -1.8, -1.57, 0.0])
    qb = np.array([0.3, -1.3, 1.6, -1.9, -1.57, 0.3])
    goal = np.array([-1.2, -1.2, 1.5, -1.9, -1.57, 0.0])
    joints = qa + np.linspace(0, 1, 8)[:, None] * (qb - qa)  # (frames, dof): the arm moves while mapped
    T = look_at([1.9, -1.4, 1.2], [0.3, 0.0, 0.35])

    mapper = idmp.Mapper()
    for q in joints:
        spheres = robot.spheres(q)  # (S, 4): x, y, z, radius in the world
        depth = render(T, [(s[:3], s[3]) for s in spheres])
        mapper.update(depth, K, T, robot_spheres=spheres)
    start = joints[-1]  # where the arm is now
    print(f"mapped {len(joints)} frames: {mapper.num_training_points} points, "
          f"start clearance on the map {idmp.plan.clearance(mapper, robot, start):.3f} m")

    result = idmp.plan.plan(mapper.snapshot(), robot, start, goal, planner="chomp",
                            config={"chomp": {"max_iterations": 300}})
    print(result)
    if not result.success:
        return 1
    dense = np.vstack([a + np.linspace(0, 1, 20, endpoint=False)[:, None] * (b - a)
                       for a, b in zip(result.trajectory[:-1], result.trajectory[1:])])
    exact = true_clearance(robot, dense).min()
    print(f"{len(result.trajectory)} waypoints over {result.t_s[-1]:.2f} s; min clearance: map "
          f"{result.min_clearance_m:.3f} m, true scene {exact:.3f} m")
    return 0 if exact > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
