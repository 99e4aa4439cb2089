"""Mapper.observed(points): 1 where a camera has seen the space, 0 behind surfaces and outside every
view; kept by save/load; input errors raise ValueError."""
import numpy as np
import pytest

import idmp
from conftest import intrinsics, look_at, render_plane

W, H, F = 80, 60, 60.0
K = intrinsics(W, H, F)
T = look_at([0.0, -0.3, 1.2], [0.0, 0.2, 0.0], up=(0, 1, 0))


def mapped(config):
    m = idmp.Mapper(config)
    m.update(render_plane(K, W, H, T, normal=[0, 0, 1], offset=0.0), K, T)
    return m


def test_observed_free_space_versus_occluded_and_unseen(coarse_config):
    m = mapped(coarse_config)
    q = np.array([[0.0, 0.2, 0.5],     # between the camera and the floor
                  [0.0, 0.2, -0.5],    # under the floor: occluded
                  [3.0, 3.0, 0.5],     # outside the view
                  [0.0, -0.3, 1.6]])   # behind the camera
    o = m.observed(q)
    assert o.dtype == np.uint8 and o.shape == (4,)
    assert o.tolist() == [1, 0, 0, 0]


def test_observed_survives_save_and_load(tmp_path, rng, coarse_config):
    m = mapped(coarse_config)
    q = np.column_stack([rng.uniform(-1, 1, 500), rng.uniform(-1, 1.5, 500), rng.uniform(-0.5, 1.5, 500)])
    before = m.observed(q)
    assert 20 < before.sum() < 480
    path = str(tmp_path / "m.idmp")
    m.save(path)
    np.testing.assert_array_equal(idmp.Mapper.load(path).observed(q), before)


def test_observed_bad_input_raises_value_error(coarse_config):
    m = mapped(coarse_config)
    with pytest.raises(ValueError):
        m.observed(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="not finite"):
        m.observed(np.array([[0.0, np.nan, 0.0]]))
