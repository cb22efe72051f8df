"""Loads do what scenes/README.md promises: the total force of a traction and of a pressure,
on any lattice and spacing, whatever depth the load region selects; the time functions
against their formulas, in the kernels; pressure follows the current positions."""

import copy
import math

import numpy as np
import pytest
from helpers import scene

from cbpd_taichi import specimen
from cbpd_taichi.solver import Solver
from cbpd_taichi.specimen import build_specimen

W, H, h = 0.03, 0.012, 0.001  # plate [m]
LATTICES = [("square", 0.0), ("square", 30.0), ("square", 45.0), ("hex", 0.0), ("hex", 17.0)]
SPACINGS = [1e-3, 0.5e-3, 0.37e-3]  # 0.37 mm does not divide the plate


def plate(lattice="square", angle=0.0, dx=1e-3, boundary=(), shapes=None, **over):
    shapes = shapes or [{"type": "rectangle", "x": [0, W], "y": [0, H]}]
    return build_specimen(
        scene(
            geometry__shapes=shapes,
            lattice__type=lattice,
            lattice__angle=angle,
            lattice__dx=dx,
            material__thickness=h,
            boundary=list(boundary),
            **over,
        )
    )


def traction_force(spec):
    """Total applied force [N] of the specimen's traction groups (body force x volume)."""
    return (spec.bamp * spec.vol[:, None]).sum(axis=0)


def reloaded(base, bc):
    """``base`` (built without loads) with the one load ``bc`` applied by the function
    build_specimen applies it with (the lattice and its families are built once per case)."""
    spec = copy.copy(base)
    n = base.n
    spec.bgroup, spec.bamp, spec.brad = np.full(n, -1, np.int32), np.zeros((n, 2)), np.zeros(n)
    spec.vgroup, spec.vmask, spec.vamp = np.full(n, -1, np.int32), np.zeros((n, 2)), np.zeros((n, 2))
    spec.groups = []
    specimen._apply_bc(spec, bc, "boundary[0]")
    return spec


@pytest.mark.parametrize("dx", SPACINGS)
@pytest.mark.parametrize("lattice,angle", LATTICES)
def test_traction_total_force_is_value_times_edge_length_times_thickness(lattice, angle, dx):
    """On the top edge (length W) and on the right edge (length H), for a normal, a shear and
    an oblique traction, with a region 1, 2 or 3 spacings deep: force = value x length x h,
    up to the edge length the particles resolve (the particles' extent plus dx: off by at most
    the gaps at the two ends, each under one particle spacing along the edge, which is up to
    sqrt(2) dx on a rotated lattice); where the lattice fits the plate (square, 0 deg, dx
    dividing W and H) exactly. (A shear traction used to get dx/W of its force.)"""
    fits = lattice == "square" and angle == 0 and abs(W / dx - round(W / dx)) < 1e-9
    base = plate(lattice, angle, dx)
    for edge, length in (("top", W), ("right", H)):
        for value in ([0.0, 1e6], [1e6, 0.0], [6e5, -8e5]):
            for rows in (1, 2, 3):
                region = (
                    {"type": "rectangle", "y": [H - rows * dx, None]}
                    if edge == "top"
                    else {"type": "rectangle", "x": [W - rows * dx, None]}
                )
                bc = {"type": "traction", "region": region, "value": value}
                spec = reloaded(base, bc)
                if rows == 2 and value[0] == 0:  # the same as a scene with the load
                    full = plate(lattice, angle, dx, [bc])
                    assert np.array_equal(full.bamp, spec.bamp) and np.array_equal(full.bgroup, spec.bgroup)
                F = traction_force(spec)
                want = np.array(value) * length * h
                err = np.abs(F - want).max() / np.abs(want).max()
                assert err <= (1e-12 if fits else 2 * dx / length), (edge, value, rows, F, want)
                # the force points along the traction
                assert abs(F[0] * value[1] - F[1] * value[0]) <= 1e-12 * np.linalg.norm(F) * np.linalg.norm(value)


def test_traction_layer_override_gives_value_over_layer():
    spec = plate(
        boundary=[
            {
                "type": "traction",
                "region": {"type": "rectangle", "y": [H - 2e-3, None]},
                "value": [0.0, 2e6],
                "layer": 4e-3,
            }
        ]
    )
    sel = spec.bgroup >= 0
    assert sel.sum() == 60
    assert np.all(spec.bamp[sel, 1] == 2e6 / 4e-3) and np.all(spec.bamp[~sel] == 0)


R0, R1 = 0.02, 0.035  # ring [m]


def ring(lattice="square", angle=0.0, dx=1e-3, rows=1, value=1e6, time=None):
    bc = {
        "type": "pressure",
        "region": {"type": "annulus", "center": [0, 0], "r": [0, R0 + rows * dx]},
        "center": [0.0, 0.0],
        "value": value,
    }
    if time:
        bc["time"] = time
    return plate(lattice, angle, dx, [bc], shapes=[{"type": "annulus", "center": [0, 0], "r": [R0, R1]}])


@pytest.mark.parametrize("rows", [1, 2, 3])
@pytest.mark.parametrize("lattice,angle", LATTICES)
def test_pressure_total_radial_force_is_value_times_mean_circumference(lattice, angle, rows):
    """scenes/README.md: the layer defaults to the ring's area over its mean circumference,
    so the radial forces add up to value x 2 pi r_mean x h, r_mean the loaded particles'
    mean radius, which lies in the loaded ring; each force is radial."""
    p = 1e6
    spec = ring(lattice, angle, rows=rows, value=p)
    sel = spec.bgroup >= 0
    r = np.linalg.norm(spec.x[sel], axis=1)
    assert R0 <= r.min() and r.max() <= R0 + rows * 1e-3 * (1 + 1e-9)
    total = float(np.sum(spec.brad * spec.vol))
    assert total == pytest.approx(p * 2 * math.pi * r.mean() * h, rel=1e-12)
    assert np.all(spec.brad[~sel] == 0) and np.all(spec.bamp == 0)
    if rows != 2:
        return
    # in the kernel: at t = 0, the body forces are radial from the centre and add up the same
    s = Solver(spec, 1e-9)
    s.compute_forces()
    b = s.bext.to_numpy() * spec.vol[:, None]
    x = spec.x
    assert np.abs(x[:, 0] * b[:, 1] - x[:, 1] * b[:, 0]).max() <= 1e-12 * np.abs(b).max() * R1
    assert np.sum(np.einsum("ij,ij->i", b, x) / np.linalg.norm(x, axis=1)) == pytest.approx(total, rel=1e-12)


def test_pressure_on_a_symmetric_ring_has_the_half_ring_resultant():
    """On the square lattice at 0 deg (symmetric about both axes): the net force vanishes and
    the upper half carries value x 2 r x h (a half ring under pressure), r between the
    inner radius and the loaded particles' mean radius, to one spacing."""
    p, dx = 1e6, 0.5e-3
    spec = ring("square", 0.0, dx, rows=1, value=p)
    x = spec.x
    b = spec.brad[:, None] * x / np.linalg.norm(x, axis=1)[:, None] * spec.vol[:, None]
    total = float(np.sum(spec.brad * spec.vol))
    assert np.abs(b.sum(axis=0)).max() <= 1e-12 * total
    upper = float(b[x[:, 1] > 0, 1].sum())
    r_mean = np.linalg.norm(x[spec.bgroup >= 0], axis=1).mean()
    assert 2 * p * R0 * h * (1 - dx / R0) <= upper <= 2 * p * r_mean * h * (1 + dx / R0)


@pytest.mark.xfail(
    strict=True,
    reason="open: a pressure puts the same force on every loaded particle, so on a "
    "lattice that is not symmetric about the centre the ring carries a net force of 0.4-2 % "
    "of its total radial load (the particles' angular density varies around the ring)",
)
@pytest.mark.parametrize("lattice,angle", [("square", 30.0), ("hex", 0.0)])
def test_pressure_on_a_ring_has_no_net_force_on_any_lattice(lattice, angle):
    spec = ring(lattice, angle, 0.5e-3, rows=1)
    x = spec.x
    b = spec.brad[:, None] * x / np.linalg.norm(x, axis=1)[:, None] * spec.vol[:, None]
    assert np.abs(b.sum(axis=0)).max() <= 1e-3 * float(np.sum(spec.brad * spec.vol))


def test_pressure_follows_the_current_positions():
    """A follower load: after a rigid rotation of the ring about its centre the forces are
    radial in the rotated configuration (they would stay in the reference directions if
    computed from X)."""
    spec = ring(rows=2)
    s = Solver(spec, 1e-9)
    x = spec.x
    th = math.radians(40)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    xr = x @ rot.T
    s.set_displacement(xr - x)
    s.compute_forces()
    b = s.bext.to_numpy()
    sel = spec.bgroup >= 0
    cos = np.einsum("ij,ij->i", b[sel], xr[sel]) / (np.linalg.norm(b[sel], axis=1) * np.linalg.norm(xr[sel], axis=1))
    assert cos.min() >= 1 - 1e-12
    cos_ref = np.einsum("ij,ij->i", b[sel], x[sel]) / (np.linalg.norm(b[sel], axis=1) * np.linalg.norm(x[sel], axis=1))
    assert cos_ref.max() < math.cos(th) + 1e-9


# the documented time functions, written out here (scenes/README.md)
FORMULAS = {
    "constant": (lambda t, p: 1.0, {}),
    "ramp": (lambda t, p: min(t / p["t1"], 1.0), {"t1": 3e-7}),
    "linear": (lambda t, p: t / p["t1"], {"t1": 3e-7}),
    "exp": (lambda t, p: math.exp(-t / p["tau"]), {"tau": 2e-7}),
}


def test_time_functions_in_the_kernels():
    """Four traction groups on the top edge and four velocity groups on the bottom edge of a
    32 mm plate, one per time function: after each step each group's applied force is
    value x 8 mm x h x f(t) and its prescribed velocity value x f(t), against the formula,
    past t1 (ramp saturates, linear does not) and over several tau."""
    kinds = sorted(FORMULAS)
    w = 0.008  # [m] band of each group along the edges
    bcs = []
    for k, kind in enumerate(kinds):
        tf = {"type": kind, **FORMULAS[kind][1]}
        xr = [k * w, (k + 1) * w]
        bcs.append(
            {
                "type": "traction",
                "region": {"type": "rectangle", "x": xr, "y": [H - 1e-3, None]},
                "value": [0.0, 1e6],
                "time": tf,
            }
        )
        bcs.append(
            {
                "type": "velocity",
                "region": {"type": "rectangle", "x": xr, "y": [None, 1e-3]},
                "components": ["y"],
                "value": -0.5,
                "time": tf,
            }
        )
    spec = plate(boundary=bcs, shapes=[{"type": "rectangle", "x": [0, 4 * w], "y": [0, H]}])
    dt = 0.5 * spec.material.stable_dt()
    s = Solver(spec, dt)
    force_groups = [g for g, grp in enumerate(spec.groups) if grp["kind"] == "traction"]
    vel_groups = [g for g, grp in enumerate(spec.groups) if grp["kind"] == "velocity"]
    for g in force_groups:  # the load at full value: exactly value x band x h (the lattice fits)
        sel = spec.bgroup == g
        assert sel.sum() == 8 and (spec.bamp[sel, 1] * spec.vol[sel]).sum() == pytest.approx(1e6 * w * h, rel=1e-12)
    seen = {kind: [] for kind in kinds}
    for n in (1, 2, 5, 9, 20, 40):
        s.step(n - s.n_steps)
        t_ = s.t
        assert t_ == pytest.approx(n * dt, rel=1e-12)
        b = s.bext.to_numpy()
        v = s.velocities()
        for kind, gf, gv in zip(kinds, force_groups, vel_groups, strict=True):
            f, par = FORMULAS[kind]
            want = f(t_, par)
            sel = spec.bgroup == gf
            F = float((b[sel, 1] * spec.vol[sel]).sum())
            assert F == pytest.approx(1e6 * w * h * want, rel=1e-12, abs=1e-12 * 1e6 * w * h), (kind, n)
            vs = v[spec.vgroup == gv, 1]
            assert np.allclose(vs, -0.5 * want, rtol=1e-12, atol=1e-12 * 0.5), (kind, n)  # to 1e-12 of the amplitude
            seen[kind].append(want)
    assert seen["ramp"][-1] == 1.0 and seen["ramp"][0] < 0.5
    assert seen["linear"][-1] > 2.0
    assert seen["exp"][-1] < math.exp(-2)
    assert seen["constant"] == [1.0] * 6
