"""Crack tip, speed, branching and fragments on constructed damage maps."""

import numpy as np
import pytest

from cbpd_taichi import lattice as lat
from cbpd_taichi.analysis import CrackTracker, fragments

DX = 1e-3
DELTA = 3e-3


@pytest.fixture(scope="module")
def plate():
    x = lat.fill(lat.Rectangle(0, 0.1, 0, 0.04), "square", DX)
    fam = lat.build_family(x, DELTA, DX, "lt")
    return x, fam


def line_damage(x, p0, p1, width=0.6 * DX):
    """Damage 1 within ``width`` of the segment p0-p1, 0 elsewhere."""
    p0, p1 = np.asarray(p0), np.asarray(p1)
    d = p1 - p0
    t = np.clip(((x - p0) @ d) / (d @ d), 0, 1)
    dist = np.linalg.norm(x - (p0 + t[:, None] * d), axis=1)
    return (dist < width).astype(float)


def test_tip_and_speed_of_a_crack_running_at_known_speed(plate):
    x, fam = plate
    origin = np.array([0.02, 0.0205])
    v = 800.0  # m/s
    tr = CrackTracker(x, fam.rows(), fam.col, np.zeros(len(x)), origin=origin, dx=DX, delta=DELTA,
                      speed_window=10e-6)
    times = np.arange(0, 60e-6, 2e-6)
    for t in times:
        tip = origin + np.array([v * t, 0.0])
        out = tr.update(t, line_damage(x, origin, tip) if t > 0 else np.zeros(len(x)))
    assert out["crack_tip_x"] == pytest.approx(origin[0] + v * times[-1], abs=DX)
    assert out["crack_tip_y"] == pytest.approx(0.0205, abs=DX)
    assert np.median(tr.speeds[10:]) == pytest.approx(v, rel=0.05)
    # initiation: first time the crack is 2 delta long
    assert tr.t_init == pytest.approx(2 * DELTA / v, abs=2.5e-6)
    assert tr.t_branch is None


def test_initial_damage_of_a_precrack_is_not_a_crack(plate):
    x, fam = plate
    d0 = 0.5 * line_damage(x, (0, 0.0205), (0.02, 0.0205), width=1.5 * DX)
    tr = CrackTracker(x, fam.rows(), fam.col, d0, origin=(0.02, 0.0205), dx=DX, delta=DELTA)
    out = tr.update(0.0, d0.copy())
    assert out["crack_length"] == 0.0 and tr.t_init is None


def test_branching_time_and_position(plate):
    x, fam = plate
    origin = np.array([0.02, 0.0205])
    bp = np.array([0.05, 0.0205])
    v = 1000.0
    tr = CrackTracker(x, fam.rows(), fam.col, np.zeros(len(x)), origin=origin, dx=DX, delta=DELTA)
    t_b = (bp[0] - origin[0]) / v
    for t in np.arange(2e-6, 70e-6, 2e-6):
        if t <= t_b:
            dmg = line_damage(x, origin, origin + [v * t, 0])
        else:
            s = v * (t - t_b)
            up = bp + s * np.array([np.cos(np.radians(30)), np.sin(np.radians(30))])
            dn = bp + s * np.array([np.cos(np.radians(30)), -np.sin(np.radians(30))])
            dmg = np.maximum.reduce([line_damage(x, origin, bp), line_damage(x, bp, up), line_damage(x, bp, dn)])
        tr.update(t, dmg)
    # two branches 2 delta apart need s sin(30) * 2 > 2 delta plus a slice: about 8 us after t_b
    assert tr.t_branch is not None
    assert t_b < tr.t_branch < t_b + 12e-6
    assert tr.branch_xy[0] == pytest.approx(bp[0], abs=4 * DELTA)


def test_fragments_of_a_cut_plate(plate):
    x, fam = plate
    i, j = fam.rows(), fam.col
    intact = np.ones(fam.n_bonds, bool)
    assert fragments(len(x), i, j, intact, np.zeros(len(x)), 20) == 1
    # cut along x = 0.05 and y = 0.02: four pieces
    for p0, p1 in (((0.0501, -1), (0.0501, 1)), ((-1, 0.0201), (1, 0.0201))):
        intact &= ~lat.segments_cross(x[i], x[j], p0, p1)
    assert fragments(len(x), i, j, intact, np.zeros(len(x)), 20) == 4
    # a 3x3 chip cut out is below the minimum fragment size
    chip = (np.abs(x[:, 0] - 0.0105) < 1.6e-3) & (np.abs(x[:, 1] - 0.0105) < 1.6e-3)
    intact &= ~(chip[i] ^ chip[j])
    assert fragments(len(x), i, j, intact, np.zeros(len(x)), 20) == 4
    assert fragments(len(x), i, j, intact, np.zeros(len(x)), 9) == 5
