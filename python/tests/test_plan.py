"""idmp.plan: robot models, batch clearance against closed-form distances, plans checked by dense
sampling against the true scene, planner config keys, the mapper's robot self-filter, input errors."""
import numpy as np
import pytest

import idmp
from conftest import intrinsics, look_at, plane_distance, plane_points, sphere_points

if not hasattr(idmp, "plan"):
    pytest.skip("idmp built without libplan (IDMP_BUILD_PLAN=OFF)", allow_module_level=True)

START = np.array([-0.9, -1.2, 1.5, -1.9, -1.57, 0.0])
GOAL = np.array([0.9, -1.2, 1.5, -1.9, -1.57, 0.0])
BALL_C, BALL_R = np.array([-0.6, -0.1, 0.3]), 0.08  # on the straight joint line
TABLE_HALF = 0.8


def field_of(points):
    f = idmp.DistanceField()
    f.insert(points)
    f.refit()
    return f


@pytest.fixture(scope="module")
def table_and_ball():
    """A table top at z = 0 under the base and a ball where the straight joint path from START to GOAL passes."""
    pts = np.vstack([plane_points(TABLE_HALF, 0.02), sphere_points(BALL_C, BALL_R, 0.02)])
    return field_of(pts)


def true_clearance(robot, q):
    """Exact clearance of each checked sphere to the table patch and the ball: (N, checked)."""
    c = robot.sphere_centers(np.atleast_2d(q))[:, robot.checked_spheres]  # (N, K, 3)
    r = robot.radii[robot.checked_spheres]
    flat = c.reshape(-1, 3)
    d = np.minimum(plane_distance(flat, TABLE_HALF), np.linalg.norm(flat - BALL_C, axis=1) - BALL_R)
    return d.reshape(c.shape[:2]) - r


def densify(traj, per_segment=20):
    u = np.linspace(0, 1, per_segment, endpoint=False)[:, None]
    dense = [a + u * (b - a) for a, b in zip(traj[:-1], traj[1:])]
    return np.vstack(dense + [traj[-1:]])


def test_models_spheres_and_base():
    ur5, panda = idmp.plan.Robot("ur5"), idmp.plan.Robot("panda")
    assert (ur5.dof, panda.dof) == (6, 7) and set(idmp.plan.robot_names()) == {"ur5", "panda"}
    s = ur5.spheres(START)
    assert s.shape == (ur5.num_spheres, 4)
    np.testing.assert_array_equal(s[:, 3], ur5.radii)
    np.testing.assert_array_equal(s[:, :3], ur5.sphere_centers(START))
    # A base pose moves every sphere rigidly: yaw 90 deg about z, then a translation.
    moved = idmp.plan.Robot("ur5", base=(1.0, -2.0, 0.5, 0.0, 0.0, np.pi / 2))
    Rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    np.testing.assert_allclose(moved.sphere_centers(START), s[:, :3] @ Rz.T + [1.0, -2.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(moved.base[:3, :3], Rz, atol=1e-15)
    batch = ur5.spheres(np.stack([START, GOAL]))
    assert batch.shape == (2, ur5.num_spheres, 4)
    np.testing.assert_array_equal(batch[1], ur5.spheres(GOAL))
    assert 0 < len(ur5.checked_spheres) < ur5.num_spheres  # the mount's spheres are not checked


def test_batch_clearance_matches_exact_distance_to_a_plane(rng):
    """Arm hanging 1 m above a 4 x 4 m floor: field clearance vs |z| - r of every checked sphere."""
    half = 2.0
    floor = field_of(plane_points(half, 0.02))
    robot = idmp.plan.Robot("ur5", base=(0, 0, 1.0, np.pi, 0, 0))  # mounted upside down: the arm hangs
    lo, hi = np.maximum(robot.lower_rad, -np.pi), np.minimum(robot.upper_rad, np.pi)
    q = rng.uniform(lo, hi, size=(60, robot.dof))
    c = robot.sphere_centers(q)
    exact = (plane_distance(c.reshape(-1, 3), half).reshape(c.shape[:2]) - robot.radii)
    keep = (c[:, :, 2] > 0.05).all(axis=1)  # above the floor (the field is unsigned without normals)
    assert keep.sum() > 20
    per = idmp.plan.clearance(floor, robot, q[keep], per_sphere=True)
    checked = robot.checked_spheres
    assert per.shape == (keep.sum(), robot.num_spheres)
    err = per[:, checked] - exact[keep][:, checked]
    assert np.sqrt(np.mean(err**2)) < 0.002 and np.abs(err).max() < 0.01
    unchecked = np.setdiff1d(np.arange(robot.num_spheres), checked)
    assert np.all(np.isinf(per[:, unchecked]))
    mins = idmp.plan.clearance(floor, robot, q[keep])
    np.testing.assert_array_equal(mins, per[:, checked].min(axis=1))
    one = idmp.plan.clearance(floor.snapshot(), robot, q[keep][0])
    assert isinstance(one, float) and one == mins[0]
    # base= overrides the robot's own base for the call: 0.2 m higher, 0.2 m more clearance.
    higher = idmp.plan.clearance(floor, robot, q[keep], base=(0, 0, 1.2, np.pi, 0, 0))
    np.testing.assert_allclose(higher - mins, 0.2, atol=0.02)


@pytest.mark.parametrize("planner", ["chomp", "rrtconnect"])
def test_plan_around_a_ball_is_collision_free_when_sampled(table_and_ball, planner):
    robot = idmp.plan.Robot("ur5")
    assert true_clearance(robot, np.stack([START, GOAL])).min() > 0
    # The straight joint line hits the ball: a plan must go around it.
    line = START + np.linspace(0, 1, 200)[:, None] * (GOAL - START)
    assert true_clearance(robot, line).min() < 0
    res = idmp.plan.plan(table_and_ball, robot, START, GOAL, planner=planner, config={"ompl": {"seed": 3}})
    assert res.success, res.reason
    traj = res.trajectory
    assert traj.shape[1] == 6 and len(res.t_s) == len(traj) and np.all(np.diff(res.t_s) > 0)
    np.testing.assert_allclose(traj[0], START, atol=1e-9)
    np.testing.assert_allclose(traj[-1], GOAL, atol=1e-9)
    exact = true_clearance(robot, densify(traj)).min()
    assert exact > 0.0, f"trajectory penetrates the true scene by {-exact:.4f} m"
    assert abs(res.min_clearance_m - exact) < 0.02


def test_failure_is_a_result_with_a_reason(table_and_ball):
    res = idmp.plan.plan(table_and_ball, "ur5", START, GOAL, planner="rrtconnect", base=(0, 0, -0.1))
    assert not res.success and not res
    assert res.reason.startswith("start in collision: sphere "), res.reason


def test_planner_keys_from_python(table_and_ball):
    keys = idmp.plan.default_config()
    assert {"chomp", "reactive", "ompl", "interactive", "reactive_max_steps"} <= set(keys)
    full = idmp.plan.check_config({"ompl": {"solve_time_s": 1.5}, "chomp": {"num_waypoints": 30}})
    assert full["ompl"]["solve_time_s"] == 1.5 and full["chomp"]["num_waypoints"] == 30
    assert full["reactive"] == keys["reactive"]  # untouched keys keep their defaults
    # A key really reaches the planner: a reactive controller with one step cannot arrive.
    res = idmp.plan.plan(table_and_ball, "ur5", START, GOAL, planner="reactive", config={"reactive_max_steps": 1})
    assert not res.success and res.reason
    with pytest.raises(ValueError, match="chomp.max_iteration"):
        idmp.plan.plan(table_and_ball, "ur5", START, GOAL, config={"chomp": {"max_iteration": 5}})
    with pytest.raises(ValueError, match="config"):
        idmp.plan.check_config({"chomp": {"learning_rate": float("nan")}})
    with pytest.raises(ValueError, match="num_waypoints"):
        idmp.plan.check_config({"chomp": {"num_waypoints": 1}})


def test_bad_arguments_name_the_argument(table_and_ball):
    f = table_and_ball
    with pytest.raises(ValueError, match="start: expected 6 joint values"):
        idmp.plan.plan(f, "ur5", START[:5], GOAL)
    with pytest.raises(ValueError, match=r"goal\[2\] is not finite"):
        idmp.plan.plan(f, "ur5", START, np.where(np.arange(6) == 2, np.nan, GOAL))
    with pytest.raises(ValueError, match="q: expected an \\(N, 7\\) array"):
        idmp.plan.clearance(f, "panda", np.zeros((3, 6)))
    with pytest.raises(ValueError, match=r"q\[1\]\[0\] is not finite"):
        idmp.plan.clearance(f, "ur5", np.array([START, [np.nan] + list(START[1:])]))
    with pytest.raises(ValueError, match="robot"):
        idmp.plan.Robot("kuka")
    with pytest.raises(ValueError, match="base"):
        idmp.plan.Robot("ur5", base=(0, 0))
    with pytest.raises(ValueError, match="base"):
        idmp.plan.Robot("ur5", base=2 * np.eye(4))
    with pytest.raises(ValueError, match="field"):
        idmp.plan.plan(np.zeros((3, 3)), "ur5", START, GOAL)
    with pytest.raises(ValueError, match="planner"):
        idmp.plan.plan(f, "ur5", START, GOAL, planner="prm")


# --- the robot self-filter --------------------------------------------------------------------------

W, H, FOCAL = 240, 180, 200.0
K = intrinsics(W, H, FOCAL)


def render_floor_and_spheres(T_W_C, spheres):
    """Depth (optical z, metres) of the floor z = 0 and the spheres (rows x, y, z, r); 0 = no hit."""
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones((H, W))], axis=-1) @ T_W_C[:3, :3].T
    o = T_W_C[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(rays[..., 2] < 0, -o[2] / rays[..., 2], np.inf)  # t is the optical z (rays have z_C = 1)
    for c, r in zip(spheres[:, :3], spheres[:, 3]):
        oc = o - c
        b = rays @ oc
        a = np.sum(rays * rays, axis=-1)
        disc = b * b - a * (oc @ oc - r * r)
        hit = disc >= 0
        ts = np.where(hit, (-b - np.sqrt(np.where(hit, disc, 0))) / a, np.inf)
        t = np.minimum(t, np.where(ts > 0, ts, np.inf))
    return np.where(np.isfinite(t) & (t < 4.0), t, 0.0).astype(np.float32)


def distance_to_spheres(p, spheres):
    return (np.linalg.norm(p[:, None, :] - spheres[None, :, :3], axis=2) - spheres[None, :, 3]).min(axis=1)


def test_self_filter_removes_an_arm_in_view():
    robot = idmp.plan.Robot("ur5")
    T = look_at([1.6, -1.2, 1.1], [0.1, 0.1, 0.35])
    qs = [START + u * (GOAL - START) * 0.3 for u in np.linspace(0, 1, 3)]
    frames = [(render_floor_and_spheres(T, robot.spheres(q)), robot.spheres(q)) for q in qs]
    on, off = idmp.Mapper(), idmp.Mapper()
    for depth, spheres in frames:
        on.update(depth, K, T, robot_spheres=spheres)
        off.update(depth, K, T)
    arm = frames[-1][1]

    def arm_points(m):
        p = m.training_points()
        return p[(distance_to_spheres(p, arm) < 0.02) & (p[:, 2] > 0.03)]

    # The arm's observed surface in the last frame, at the map's resolution: the reference count.
    depth = frames[-1][0]
    v, u = np.nonzero(depth)
    z = depth[v, u]
    pts_W = np.column_stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z]) @ T[:3, :3].T + T[:3, 3]
    on_arm = pts_W[np.abs(distance_to_spheres(pts_W, arm)) < 1e-3]
    voxels = len(np.unique(np.floor(on_arm / on.config.field.resolution_m), axis=0))
    assert voxels > 100
    assert len(arm_points(off)) >= 0.5 * voxels  # unfiltered, the arm is mapped as an obstacle
    assert len(arm_points(on)) <= 0.001 * voxels  # filtered, it is not
    floor_on = np.sum(np.abs(on.training_points()[:, 2]) < 0.01)
    floor_off = np.sum(np.abs(off.training_points()[:, 2]) < 0.01)
    assert floor_on >= 0.95 * floor_off  # ... and the rest of the scene still is


def test_robot_spheres_bad_input():
    m = idmp.Mapper()
    T = look_at([1.6, -1.2, 1.1], [0.1, 0.1, 0.35])
    depth = render_floor_and_spheres(T, np.zeros((0, 4)))
    with pytest.raises(ValueError, match="robot_spheres: expected an \\(M, 4\\) array"):
        m.update(depth, K, T, robot_spheres=np.zeros((3, 3)))
    bad = np.array([[0, 0, 0.5, 0.1], [0, 0, 0.7, np.nan]])
    with pytest.raises(ValueError, match=r"robot_spheres\[1\]: radius"):
        m.update(depth, K, T, robot_spheres=bad)
    with pytest.raises(ValueError, match=r"robot_spheres\[0\]: radius -0.1"):
        m.update(depth, K, T, robot_spheres=np.array([[0, 0, 0.5, -0.1]]))
    with pytest.raises(ValueError, match=r"robot_spheres\[0\]: centre"):
        m.update(depth, K, T, robot_spheres=np.array([[np.inf, 0, 0, 0.1]]))
    assert m.num_training_points == 0  # nothing was integrated
    m.update(depth, K, T, robot_spheres=np.zeros((0, 4)))  # no spheres: the plain update
    assert m.num_training_points > 0
