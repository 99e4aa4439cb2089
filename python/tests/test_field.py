"""idmp.DistanceField on analytic point sets: closed-form distances, finite-difference gradients, errors."""
import threading

import numpy as np
import pytest

import idmp
from conftest import plane_distance, plane_points, sphere_points


def build(points, cfg=None):
    f = idmp.DistanceField(cfg)
    ids = f.insert(points)
    f.refit()
    return f, ids


def band(rng, n, lo, hi, dmin, dmax, dist):
    """Uniform samples in the box [lo, hi] whose true distance lies in [dmin, dmax]."""
    q = rng.uniform(lo, hi, size=(20 * n, 3))
    d = dist(q)
    return q[(d >= dmin) & (d <= dmax)][:n]


def test_plane_against_closed_form(rng):
    half = 0.5
    f, ids = build(plane_points(half, 0.015))
    assert ids.dtype == np.uint32 and len(ids) == len(f)
    q = band(rng, 1500, -0.8, 0.8, 0.02, 0.6, lambda x: plane_distance(x, half))
    d, g, v = f.query(q)
    err = d - plane_distance(q, half)
    assert np.sqrt(np.mean(err**2)) < 0.005
    assert d.shape == (len(q),) and g.shape == (len(q), 3) and v.shape == (len(q),)
    # Above the interior of the patch the gradient is the plane normal, pointing away from it.
    inner = (np.abs(q[:, 0]) < 0.3) & (np.abs(q[:, 1]) < 0.3)
    cos = np.sum(g[inner] * np.sign(q[inner, 2:3]) * np.array([0, 0, 1.0]), axis=1) / np.linalg.norm(g[inner], axis=1)
    assert np.mean(cos) > 0.99


def test_sphere_against_closed_form(rng):
    c, r = np.array([0.1, -0.2, 0.3]), 0.15
    f, _ = build(sphere_points(c, r, 0.015))
    dist = lambda x: np.abs(np.linalg.norm(x - c, axis=1) - r)
    q = band(rng, 1500, c - 0.8, c + 0.8, 0.02, 0.6, dist)
    d, g, _ = f.query(q, variance=False)
    assert np.sqrt(np.mean((d - dist(q)) ** 2)) < 0.005
    outward = (q - c) / np.linalg.norm(q - c, axis=1, keepdims=True)
    outward *= np.sign(np.linalg.norm(q - c, axis=1) - r)[:, None]
    cos = np.sum(g * outward, axis=1) / np.linalg.norm(g, axis=1)
    assert np.mean(cos) > 0.99


def test_gradient_matches_finite_differences(rng):
    c, r = np.zeros(3), 0.2
    f, _ = build(sphere_points(c, r, 0.02))
    q = band(rng, 200, -0.6, 0.6, 0.05, 0.3, lambda x: np.abs(np.linalg.norm(x, axis=1) - r))
    d0, g, _ = f.query(q, variance=False)
    h = 1e-4
    fd = np.empty_like(g)
    smooth = np.ones(len(q), dtype=bool)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        dp = f.query(q + e, gradient=False, variance=False)[0]
        dm = f.query(q - e, gradient=False, variance=False)[0]
        fd[:, k] = (dp - dm) / (2 * h)
        # Beyond a few length scales the distance is capped at the nearest training point's, whose
        # gradient turns at the points' Voronoi faces: a difference straddling one is no derivative.
        smooth &= np.abs((dp - d0) - (d0 - dm)) / h < 1e-3
    assert smooth.sum() >= 0.8 * len(q)
    # The exact derivative where its length is within 0.2 of 1; elsewhere its direction at the clamped
    # length (docs/method.md; the cap just inside 3 l rises at half the rate of the nearest point's distance).
    n = np.linalg.norm(fd, axis=1)
    exact = smooth & (np.abs(n - 1.0) < 0.19)
    clamped = smooth & (np.abs(n - 1.0) > 0.21)
    assert exact.sum() >= 0.75 * len(q)
    np.testing.assert_allclose(g[exact], fd[exact], atol=1e-3)
    gn = np.linalg.norm(g[clamped], axis=1)
    np.testing.assert_allclose(gn, np.where(n[clamped] > 1.0, 1.2, 0.8), atol=1e-3)
    np.testing.assert_allclose(g[clamped] / gn[:, None], fd[clamped] / n[clamped][:, None], atol=1e-3)


def test_optional_outputs_are_none():
    f, _ = build(plane_points(0.2, 0.02))
    q = np.array([[0.0, 0.0, 0.1], [0.05, 0.0, -0.2]])
    d, g, v = f.query(q, gradient=False, variance=False)
    assert g is None and v is None and d.shape == (2,)
    d2, g2, v2 = f.query(q)
    np.testing.assert_array_equal(d, d2)  # skipping outputs must not change the distance


def test_empty_field_is_infinite():
    d, g, _ = idmp.DistanceField().query(np.zeros((3, 3)))
    assert np.all(np.isinf(d)) and np.all(g == 0)


def test_nan_input_names_the_index():
    f = idmp.DistanceField()
    pts = plane_points(0.1, 0.02)
    pts[7, 1] = np.nan
    with pytest.raises(ValueError, match=r"\[7\] is not finite"):
        f.insert(pts)
    assert len(f) == 0  # all or nothing
    f.insert(plane_points(0.1, 0.02))
    f.refit()
    q = np.zeros((5, 3))
    q[3, 2] = np.inf
    with pytest.raises(ValueError, match=r"\[3\] is not finite"):
        f.query(q)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        f.query(np.zeros((4, 2)))


def test_remove_and_move(rng):
    pts = plane_points(0.3, 0.02)
    f, ids = build(pts)
    q = np.array([[0.0, 0.0, 0.25]])
    assert f.query(q)[0][0] == pytest.approx(0.25, abs=0.005)
    f.move(ids, pts + [0, 0, 0.1])  # lift the plane by 10 cm
    f.refit()
    assert f.query(q)[0][0] == pytest.approx(0.15, abs=0.005)
    f.remove(ids)
    f.refit()
    assert np.isinf(f.query(q)[0][0]) and len(f) == 0
    with pytest.raises(ValueError):
        f.remove(ids[:1])  # no longer live
    with pytest.raises(ValueError, match="ids"):
        f.remove(np.array([-1]))


def test_queries_run_concurrently_with_refit(rng):
    # Queries read the last published snapshot; they must stay valid while another thread refits.
    f, _ = build(plane_points(0.3, 0.02))
    q = rng.uniform(-0.3, 0.3, size=(2000, 3))
    errors = []

    def reader():
        try:
            for _ in range(20):
                d, _, _ = f.query(q)
                assert np.all(np.isfinite(d))
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    t = threading.Thread(target=reader)
    t.start()
    for k in range(5):
        f.insert(sphere_points([0, 0, 0.5 + 0.1 * k], 0.05, 0.02))
        f.refit()
    t.join()
    assert not errors


def test_query_signed_box_with_outward_normals():
    # Faces of a 20 cm cube with outward normals: the centre is inside (negative), the signed
    # gradient points out; a point 10 cm beyond a face is outside.
    s = np.arange(-0.1, 0.1001, 0.02)
    pts, nrm = [], []
    for a in range(3):
        for sign in (-1.0, 1.0):
            for u in s:
                for v in s:
                    p = np.zeros(3)
                    p[a] = 0.1 * sign
                    p[(a + 1) % 3] = u
                    p[(a + 2) % 3] = v
                    n = np.zeros(3)
                    n[a] = sign
                    pts.append(p)
                    nrm.append(n)
    f = idmp.DistanceField()
    f.insert(np.array(pts), normals=np.array(nrm))
    f.refit()
    sd, g = f.query_signed(np.array([[0.0, 0.0, 0.03], [0.0, 0.0, 0.2]]))
    d, _, _ = f.query(np.array([[0.0, 0.0, 0.03], [0.0, 0.0, 0.2]]))
    assert sd[0] < 0 and sd[1] > 0
    assert np.allclose(np.abs(sd), d)
    assert g[0, 2] > 0.5  # out through the nearest (+z) face
    with pytest.raises(ValueError):
        f.insert(np.zeros((2, 3)), normals=np.zeros((3, 3)))
