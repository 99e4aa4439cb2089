"""Shared generators for the idmp binding tests: analytic scenes, pinhole rendering (numpy only)."""
import numpy as np
import pytest

import idmp


def plane_points(half, spacing, z=0.0):
    """Grid samples of the square |x|,|y| <= half in the plane z."""
    g = np.arange(-half, half + 1e-9, spacing)
    x, y = np.meshgrid(g, g, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)])


def plane_distance(q, half, z=0.0):
    """Exact distance to the square patch |x|,|y| <= half at height z."""
    dx = np.maximum(np.abs(q[:, 0]) - half, 0.0)
    dy = np.maximum(np.abs(q[:, 1]) - half, 0.0)
    return np.sqrt(dx**2 + dy**2 + (q[:, 2] - z) ** 2)


def sphere_points(centre, radius, spacing):
    """Near-uniform (Fibonacci) samples of a sphere with about `spacing` between neighbours."""
    n = int(np.ceil(4 * np.pi * radius**2 / spacing**2))
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5**0.5) * i
    u = np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
    return np.asarray(centre) + radius * u


def intrinsics(width, height, f):
    return np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1.0]])


def look_at(eye, target, up=(0, 0, 1)):
    """T_W_C of an optical frame (x right, y down, z forward) at eye looking at target."""
    eye, target, up = map(np.asarray, (eye, target, up))
    z = target - eye
    z = z / np.linalg.norm(z)
    x = np.cross(z, up)
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = eye
    return T


def render_plane(K, width, height, T_W_C, normal, offset):
    """Depth (z along the optical axis, metres) of the infinite plane n.x = offset; 0 where not hit."""
    u, v = np.meshgrid(np.arange(width), np.arange(height))
    rays_C = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], axis=-1)
    R, c = T_W_C[:3, :3], T_W_C[:3, 3]
    n = np.asarray(normal, float)
    denom = rays_C @ (R.T @ n)  # n . (R r)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (offset - n @ c) / denom
    return np.where(np.isfinite(t) & (t > 0), t, 0.0).astype(np.float32)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def coarse_config():
    """A 4 cm map: same method, fewer points, so mapper tests stay fast on a loaded machine."""
    return idmp.Config().at_resolution(0.04)
