"""Lattices, families, pre-cracks, time-step refusal."""

import math

import numpy as np
import pytest
from helpers import scene

from cbpd_taichi import lattice as lat
from cbpd_taichi.simulation import TimeStepError, choose_dt
from cbpd_taichi.specimen import SceneError, build_specimen


@pytest.mark.parametrize("kind", ["square", "hex"])
@pytest.mark.parametrize("rule", ["partial_area", "lt", "le"])
@pytest.mark.parametrize("angle", [0.0, 30.0])
def test_neighbour_search_equals_brute_force(kind, rule, angle):
    shape = lat.rectangle_with_hole(0, 0.02, 0, 0.015, (0.01, 0.0075), 0.004)
    x = lat.fill(shape, kind, 1e-3, angle)
    a = lat.build_family(x, 3e-3, 1e-3, rule, kind, angle)
    b = lat.brute_force_family(x, 3e-3, 1e-3, rule, kind, angle)
    assert np.array_equal(a.row_ptr, b.row_ptr) and np.array_equal(a.col, b.col)
    np.testing.assert_allclose(a.beta, b.beta, rtol=0, atol=1e-15)
    assert np.array_equal(a.col[a.rev], a.rows())  # rev is the reverse bond
    assert a.beta.max() == 1.0 and a.beta.min() > 0


def test_family_sizes():
    x = lat.fill(lat.Rectangle(0, 0.02, 0, 0.02), "square", 1e-3)
    centre = int(np.argmin(np.linalg.norm(x - 0.01, axis=1)))
    for rule, count in (("lt", 24), ("le", 28)):  # the paper counts 25 including the centre
        f = lat.build_family(x, 3e-3, 1e-3, rule)
        assert f.row_ptr[centre + 1] - f.row_ptr[centre] == count
    f = lat.build_family(x, 3e-3, 1e-3, "partial_area")
    beta = f.beta[f.row_ptr[centre] : f.row_ptr[centre + 1]]
    # the weighted family area equals the horizon disc (up to the sampling of cells)
    assert (beta.sum() + 1) * 1e-6 == pytest.approx(math.pi * 9e-6, rel=0.01)


def test_lattice_fill_and_rotation():
    ring = lat.Annulus((0, 0), 0.08, 0.15)
    for angle in (0, 15, 30, 45):
        x = lat.fill(ring, "square", 2e-3, angle)
        r = np.linalg.norm(x, axis=1)
        assert r.min() >= 0.08 and r.max() < 0.15
        assert len(x) == pytest.approx(math.pi * (0.15**2 - 0.08**2) / 4e-6, rel=0.02)
    xh = lat.fill(lat.Rectangle(0, 0.01, 0, 0.01), "hex", 1e-3)
    d = np.linalg.norm(xh[1:] - xh[:-1], axis=1)
    assert d.min() == pytest.approx(1e-3)


def test_precrack_cuts_exactly_the_crossing_bonds():
    x = lat.fill(lat.Rectangle(0, 0.03, 0, 0.02), "square", 1e-3, 15.0)
    fam = lat.build_family(x, 3e-3, 1e-3, "partial_area", "square", 15.0)
    y0, xa, xb = 0.0101, 0.0, 0.0153  # horizontal crack from the left edge
    cut = lat.crack_cut_mask(x, fam, [((xa, y0), (xb, y0))])
    i, j = fam.rows(), fam.col
    # independent test: the bond's end points are on opposite sides and it meets
    # the line y = y0 inside [xa, xb]
    yi, yj = x[i, 1] - y0, x[j, 1] - y0
    opposite = yi * yj < 0
    tcross = np.where(opposite, yi / np.where(opposite, yi - yj, 1.0), 0.0)
    xc = x[i, 0] + tcross * (x[j, 0] - x[i, 0])
    expected = opposite & (xc >= xa) & (xc <= xb)
    assert cut.sum() > 50
    assert np.array_equal(cut, expected)
    assert np.array_equal(cut, cut[fam.rev])  # both directions


def test_time_step_refusal_and_warning():
    spec = build_specimen(scene())
    dt_stable = spec.material.stable_dt()
    with pytest.raises(TimeStepError) as err:
        choose_dt(spec, {"dt": 1.5 * dt_stable})
    assert err.value.key == "time.dt" and f"{dt_stable:.4g}" in str(err.value)
    with pytest.warns(UserWarning, match="above the stable time step"):
        dt, _ = choose_dt(spec, {"dt": 1.5 * dt_stable, "allow_unstable_dt": True})
    assert dt == 1.5 * dt_stable
    assert choose_dt(spec, {"safety": 0.5})[0] == pytest.approx(0.5 * dt_stable)


def test_empty_geometry_and_idle_crack_are_refused():
    with pytest.raises(SceneError) as err:
        build_specimen(scene(geometry__shapes=[{"type": "rectangle", "x": [0, 1e-4], "y": [0, 1e-4]}]))
    assert err.value.key == "geometry.shapes"
    with pytest.raises(SceneError) as err:
        build_specimen(scene(geometry__cracks=[{"from": [1.0, 1.0], "to": [2.0, 1.0]}]))
    assert err.value.key == "geometry.cracks[0]"


# The P-wave speed is tested against the lattice's own dispersion in test_waves.py (it replaced a
# pulse-peak speed in a strip compared with the continuum within 3 %).
