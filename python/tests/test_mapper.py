"""idmp.Mapper from synthetic depth images / point clouds rendered in numpy; save/load; input errors."""
import threading

import numpy as np
import pytest

import idmp
from conftest import intrinsics, look_at, render_plane

W, H, F = 80, 60, 60.0
K = intrinsics(W, H, F)
# A camera 1.2 m above the floor z = 0, looking down and slightly forward.
T = look_at([0.0, -0.3, 1.2], [0.0, 0.2, 0.0], up=(0, 1, 0))


def floor_depth():
    return render_plane(K, W, H, T, normal=[0, 0, 1], offset=0.0)


def floor_queries(rng, n=300):
    """Points above the part of the floor the camera sees well, with their true distance z."""
    q = np.column_stack([rng.uniform(-0.2, 0.2, n), rng.uniform(0.0, 0.4, n), rng.uniform(0.05, 0.4, n)])
    return q, q[:, 2]


def test_update_from_rendered_plane(rng, coarse_config):
    m = idmp.Mapper(coarse_config)
    stats = m.update(floor_depth(), K, T)
    assert stats["points_in"] > 100 and stats["inserted"] > 100
    assert stats["train_points"] == m.num_training_points == len(m.training_points())
    assert set(stats) >= {"fused", "removed", "ms_total", "ms_refit"}
    tp = m.training_points()
    assert tp.shape[1] == 3 and np.abs(tp[:, 2]).max() < 0.01  # every training point lies on the floor
    q, truth = floor_queries(rng)
    d, g, v = m.query(q)
    assert np.sqrt(np.mean((d - truth) ** 2)) < 0.01
    assert np.mean(g[:, 2]) > 0.97 and np.all(v >= 0)


def test_update_stats_dict_has_every_field(coarse_config):
    """The dict is filled by UpdateStats' field visitor: every count (refit_leaves too) and stage time."""
    m = idmp.Mapper(coarse_config)
    stats = m.update(floor_depth(), K, T)
    counts = {"points_in", "fused", "removed", "inserted", "train_points", "refit_leaves"}
    stages = {"ms_" + s for s in ("points", "frustum_field", "cull", "query", "rules", "refit", "total")}
    assert set(stats) == counts | stages
    assert all(isinstance(stats[k], int) for k in counts)
    assert all(isinstance(stats[k], float) for k in stages)
    assert stats["refit_leaves"] > 0  # the first update fits every leaf its points fall in


def test_uint16_with_scale_matches_float(rng, coarse_config):
    depth = floor_depth()
    mm = np.round(depth * 1000).astype(np.uint16)
    a, b = idmp.Mapper(coarse_config), idmp.Mapper(coarse_config)
    a.update(mm.astype(np.float32) / 1000, K, T)
    b.update(mm, K, T, depth_scale=1000.0)
    q, _ = floor_queries(rng)
    np.testing.assert_allclose(a.query(q)[0], b.query(q)[0], atol=1e-6)
    with pytest.raises(ValueError, match="depth_scale"):
        a.update(depth, K, T, depth_scale=1000.0)  # float depth is metres already


def test_two_cameras_as_list(rng, coarse_config):
    T2 = look_at([0.3, -0.3, 1.2], [0.0, 0.2, 0.0], up=(0, 1, 0))
    d2 = render_plane(K, W, H, T2, normal=[0, 0, 1], offset=0.0)
    m = idmp.Mapper(coarse_config)
    stats = m.update([floor_depth(), d2], K, np.stack([T, T2]))
    assert stats["inserted"] > 100
    with pytest.raises(ValueError, match="T_W_C"):
        m.update([floor_depth(), d2], K, T)  # one pose for two cameras is a mistake, not a broadcast


def test_update_points_renders_a_cloud(rng, coarse_config):
    # Floor samples in the world frame; the binding renders them into a depth image for K at T.
    g = np.arange(-0.5, 0.5, 0.01)
    x, y = np.meshgrid(g, g + 0.2)
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    m = idmp.Mapper(coarse_config)
    stats = m.update_points(pts, T, K, W, H)
    assert stats["inserted"] > 100
    q, truth = floor_queries(rng)
    assert np.sqrt(np.mean((m.query(q)[0] - truth) ** 2)) < 0.01
    # The same cloud in the camera frame gives the same map.
    Tinv = np.linalg.inv(T)
    pts_C = pts @ Tinv[:3, :3].T + Tinv[:3, 3]
    m2 = idmp.Mapper(coarse_config)
    m2.update_points(pts_C, T, K, W, H, frame="camera")
    np.testing.assert_allclose(m2.query(q)[0], m.query(q)[0], atol=1e-9)
    bad = pts.copy()
    bad[11] = np.nan
    with pytest.raises(ValueError, match=r"points\[11\]"):
        m.update_points(bad, T, K, W, H)


def test_bad_inputs_raise_value_error(coarse_config):
    m = idmp.Mapper(coarse_config)
    depth = floor_depth()
    bad_T = T.copy()
    bad_T[0, 3] = np.nan
    with pytest.raises(ValueError, match="camera 0"):
        m.update(depth, K, bad_T)
    with pytest.raises(ValueError, match="K"):
        m.update(depth, np.eye(4), T)
    skew = K.copy()
    skew[0, 1] = 0.5
    with pytest.raises(ValueError, match="skew"):
        m.update(depth, skew, T)
    with pytest.raises(ValueError, match="bottom row"):
        m.update(depth, K, np.ones((4, 4)))
    not_rigid = T.copy()
    not_rigid[:3, :3] *= 2
    with pytest.raises(ValueError, match="camera 0"):
        m.update(depth, K, not_rigid)
    q = np.zeros((6, 3))
    q[4, 0] = np.nan
    with pytest.raises(ValueError, match=r"\[4\]"):
        m.query(q)
    assert m.num_training_points == 0  # nothing above changed the map


def test_save_load_round_trip(tmp_path, rng, coarse_config):
    m = idmp.Mapper(coarse_config)
    m.update(floor_depth(), K, T)
    path = str(tmp_path / "floor.idmpmap")
    m.save(path)
    r = idmp.Mapper.load(path)
    assert r.config == m.config
    np.testing.assert_array_equal(r.training_points(), m.training_points())
    q = rng.uniform(-0.5, 0.5, size=(200, 3))
    for a, b in zip(m.query(q), r.query(q)):
        np.testing.assert_array_equal(a, b)
    with open(path, "r+b") as fh:  # flip one byte: the checksum must catch it
        fh.seek(40)
        byte = fh.read(1)
        fh.seek(40)
        fh.write(bytes([byte[0] ^ 0xFF]))
    with pytest.raises(ValueError, match="floor.idmpmap"):
        idmp.Mapper.load(path)


def test_query_during_update_reads_a_complete_map(rng, coarse_config):
    m = idmp.Mapper(coarse_config)
    m.update(floor_depth(), K, T)
    q, _ = floor_queries(rng, 1000)
    seen = []

    def reader():
        for _ in range(30):
            seen.append(np.all(np.isfinite(m.query(q, gradient=False, variance=False)[0])))

    t = threading.Thread(target=reader)
    t.start()
    for k in range(3):
        Tk = look_at([0.05 * k, -0.3, 1.2], [0.0, 0.2, 0.0], up=(0, 1, 0))
        m.update(render_plane(K, W, H, Tk, normal=[0, 0, 1], offset=0.0), K, Tk)
    t.join()
    assert all(seen)


def test_oversized_camera_raises_value_error_naming_the_argument(coarse_config):
    # Issue 14 item 14: 100000 x 100000 used to allocate the image first and raise MemoryError.
    m = idmp.Mapper(coarse_config)
    pts = np.array([[0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="width = 100000"):
        m.update_points(pts, np.eye(4), K, 100000, 100000)
    with pytest.raises(ValueError, match="height = 100000"):
        m.update_points(pts, np.eye(4), K, 640, 100000)
    with pytest.raises(ValueError, match="width = 0"):
        m.update_points(pts, np.eye(4), K, 0, 480)
    assert m.num_training_points == 0


def test_load_of_a_directory_or_non_map_raises_value_error(tmp_path):
    # Issue 14 item 7: a directory gave RuntimeError (basic_filebuf::underflow) without the file name.
    d = tmp_path / "not_a_map"
    d.mkdir()
    with pytest.raises(ValueError, match="not_a_map.*is a directory"):
        idmp.Mapper.load(str(d))
    f = tmp_path / "text.map"
    f.write_bytes(b"hello, this is no map" * 100)
    with pytest.raises(ValueError, match="text.map.*bad magic"):
        idmp.Mapper.load(str(f))
