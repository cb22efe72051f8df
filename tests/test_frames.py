"""Saved-state helpers: field extraction and VTU export."""

import numpy as np
import pytest
from helpers import require_module

from cbpd_taichi.frames import default_size, field_of, write_vtu


def fake_state(n=12):
    rng = np.random.default_rng(0)
    return {
        "t": np.float64(1e-5),
        "u": rng.standard_normal((n, 2)).astype(np.float32) * 1e-6,
        "v": rng.standard_normal((n, 2)).astype(np.float32),
        "W": rng.random(n).astype(np.float32),
        "damage": rng.random(n).astype(np.float32),
    }


def test_field_of():
    st = fake_state()
    assert np.allclose(field_of(st, "displacement"), np.linalg.norm(st["u"], axis=1))
    assert np.array_equal(field_of(st, "uy"), st["u"][:, 1])
    assert np.allclose(field_of(st, "velocity"), np.linalg.norm(st["v"], axis=1))
    assert field_of(st, "energy") is st["W"] and field_of(st, "damage") is st["damage"]
    with pytest.raises(ValueError):
        field_of(st, "temperature")


def test_default_size_follows_aspect():
    x = np.array([[0, 0], [0.228, 0.076]])
    w, h = default_size(x)
    assert w == 960 and 240 <= h < 500 and h % 2 == 0


def test_vtu_roundtrip(tmp_path):
    meshio = require_module("meshio")
    st = fake_state()
    x = np.stack([np.arange(12) * 1e-3, np.zeros(12)], axis=1)
    p = write_vtu(tmp_path / "s.vtu", x, st)
    m = meshio.read(p)
    assert m.points.shape == (12, 3)
    np.testing.assert_allclose(m.points[:, :2], x + st["u"], rtol=1e-6)
    np.testing.assert_allclose(m.point_data["damage"], st["damage"], rtol=1e-6)
    assert m.point_data["displacement"].shape == (12, 3)
    np.testing.assert_allclose(m.point_data["strain_energy_density"], st["W"], rtol=1e-6)
