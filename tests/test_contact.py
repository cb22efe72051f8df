"""Contact and rigid impactors (cbpd_taichi/forces/) against independent statements.

Each claim is checked against a closed form or a NumPy statement written here: the cell list
against a brute-force pair search, the contact force against its formula, the impactors'
distance against the closed-form distance of a disc and a box, momentum and energy against
conservation, the contact time of a bar against 2 L / c, and a contact that never happens
against the run without contact, bitwise.
"""

import copy
import math

import numpy as np
import pytest

from cbpd_taichi import cli, schema
from cbpd_taichi.forces import contact as ct
from cbpd_taichi.simulation import Simulation
from cbpd_taichi.specimen import SceneError, build_specimen

GLASS = {"E": 72e9, "nu": 0.22, "rho": 2440.0, "G_c": 1.0e6, "plane": "stress", "thickness": 0.001}


def two_discs(v=50.0, gap=0.0035, **extra):
    """Two glass discs (radius 10 mm, dx = 1 mm) a gap apart (beyond the horizon, so unbonded),
    flying at each other at +-v [m/s]."""
    c2 = 0.02 + gap
    return schema.validate(
        {
            "name": "two_discs",
            "geometry": {
                "shapes": [
                    {"type": "circle", "center": [0.0, 0.0], "radius": 0.01},
                    {"type": "circle", "center": [c2, 0.0], "radius": 0.01},
                ]
            },
            "lattice": {"dx": 0.001},
            "horizon": {"m": 3},
            "material": dict(GLASS),
            "initial": [
                {"type": "velocity", "region": {"type": "circle", "center": [0, 0], "radius": 0.0101}, "value": [v, 0]},
                {
                    "type": "velocity",
                    "region": {"type": "circle", "center": [c2, 0], "radius": 0.0101},
                    "value": [-v, 0.0],
                },
            ],
            "contact": {},
            "time": {"t_end": 80e-6},
            **extra,
        }
    )


def momentum(s):
    p = (s.velocities() * s.spec.vol[:, None]).sum(axis=0) * s.rho
    for term in s.terms:
        if hasattr(term, "M"):
            p = p + (term.M[:, None] * term.free[:, None] * term.V).sum(axis=0)
    return p


def held(e):
    return e["kinetic"] + e["strain"] + e["dissipated"] + e["contact"] + e["friction"] + e["impactor_kinetic"]


# --------------------------------------------------------------------------- the cell list


def test_candidates_are_the_brute_force_pairs():
    """After random displacements, each particle's candidates are exactly the particles within
    d_c + skin (NumPy brute force) less those joined by an unbreakable bond, sorted by index,
    with the CSR index of their bond (-1 where there is none or it is broken)."""
    sc = two_discs(gap=0.004)
    sim = Simulation.from_scene(sc)
    s = sim.solver
    term = s.terms[0]
    rng = np.random.default_rng(3)
    u = rng.normal(0.0, 0.25e-3, (s.n, 2))
    s.set_displacement(u)
    # break a few bonds, so that broken, intact and absent bonds all occur
    st = s.state.bond.to_numpy()
    st[rng.choice(s.n_bonds, 400, replace=False)] = 0
    s.state.bond.from_numpy(st)
    term.rebuild(s.u)
    x = s.spec.x + u
    rc = term.d_c + term.skin
    fam = s.spec.family
    cand, candb, nc = term.cand.to_numpy(), term.candb.to_numpy(), term.ncand.to_numpy()
    for i in range(s.n):
        d = np.linalg.norm(x - x[i], axis=1)
        js = [j for j in np.nonzero(d < rc)[0] if j != i]
        row = {int(fam.col[b]): b for b in range(fam.row_ptr[i], fam.row_ptr[i + 1])}
        want = []
        for j in js:
            b = row.get(int(j), -1)
            if b >= 0 and st[b] == 3:
                continue
            want.append((int(j), b if (b >= 0 and st[b] == 1) else -1))
        got = list(zip(cand[i, : nc[i]].tolist(), candb[i, : nc[i]].tolist(), strict=True))
        assert got == sorted(want), i


def test_contact_force_is_its_formula():
    """f_i = sum_j c_c (d_c - r) V_j e_ji over the pairs closer than d_c that no intact bond
    joins: NumPy against the kernel, on the two discs pressed into each other, with random
    displacements (so that bonded pairs come within d_c too) and some bonds broken."""
    sc = two_discs(gap=0.004)
    s = Simulation.from_scene(sc).solver
    term = s.terms[0]
    x0 = s.spec.x
    rng = np.random.default_rng(5)
    u = rng.normal(0.0, 0.12e-3, (s.n, 2))
    right = x0[:, 0] > 0.012
    u[right, 0] -= 0.004 + 0.35e-3  # the right disc pushed 0.35 mm into the left
    s.set_displacement(u)
    st = s.state.bond.to_numpy()
    st[rng.choice(s.n_bonds, 300, replace=False)] = 0
    s.state.bond.from_numpy(st)
    s._apply_terms(s.u, book=False)
    fc = s.fc.to_numpy()
    x = x0 + u
    fam = s.spec.family
    want = np.zeros_like(fc)
    n_bonded_close = 0
    for i in range(s.n):
        d = x[i] - x
        r = np.linalg.norm(d, axis=1)
        m = (r < term.d_c) & (r > 0)
        for b in range(fam.row_ptr[i], fam.row_ptr[i + 1]):
            j = fam.col[b]
            if m[j] and st[b] != 0:  # an intact bond: no contact
                m[j] = False
                n_bonded_close += 1
        want[i] = (term.c_c * (term.d_c - r[m]) * s.spec.vol[m] / r[m])[:, None].T @ d[m]
    assert np.abs(want).max() > 0 and n_bonded_close > 0
    np.testing.assert_allclose(fc, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


def test_contact_constant_is_the_share_of_the_bond_sum():
    """c_c V = alpha c_n sum_j V_j/|xi_j|, and the lattice sum is the continuum's
    2 pi h (delta - dx/sqrt(pi)) (the particle's own cell left out) within 5 %."""
    spec = build_specimen(two_discs())
    mat = spec.material
    vol = float(spec.vol.mean())
    c = ct.contact_constant(mat, 0.125, vol)
    st = mat.stencil()
    lattice_sum = float(np.sum(st.beta * st.area * mat.thickness / np.linalg.norm(st.xi, axis=1)))
    assert c * vol == pytest.approx(0.125 * mat.c_n * lattice_sum, rel=1e-12)
    assert lattice_sum == pytest.approx(
        2 * math.pi * mat.thickness * (mat.delta - mat.dx / math.sqrt(math.pi)), rel=0.05
    )
    # the stable step: two contacts add 2 alpha of the bond stretch sum
    dt0 = mat.stable_dt()
    assert ct.stable_dt(mat, 0.125) == pytest.approx(
        math.sqrt(2 * mat.rho / (2 * mat.rho / dt0**2 + 0.25 * mat.c_n * lattice_sum)), rel=1e-12
    )


# --------------------------------------------------------------------------- conservation


@pytest.fixture(scope="module")
def collision():
    """The two discs colliding at 100 m/s closing speed and flying apart (80 us)."""
    sim = Simulation.from_scene(two_discs())
    s = sim.solver
    p0 = momentum(s)
    rows = []
    for _ in range(40):
        sim.step(int(round(2e-6 / s.dt)))
        e = s.energies()
        rows.append((s.t, e, momentum(s), s.terms[0].measures()["closest"]))
    return s, p0, rows


def test_collision_conserves_momentum(collision):
    s, p0, rows = collision
    scale = s.rho * s.spec.vol.sum() * 50.0
    for _, _, p, _ in rows:
        assert np.abs(p - p0).max() < 1e-12 * scale


def test_collision_closes_the_energy_balance(collision):
    s, _, rows = collision
    touched = [c for *_, c in rows if c < 1]
    assert touched, "the discs never touched"
    for _, e, _, _ in rows:
        assert abs(held(e) - e["external_work"]) < 5e-3 * e["external_work"]
    # they touched and separated, and no pair came closer than 0.75 d_c at 100 m/s
    assert min(touched) > 0.75
    assert rows[-1][3] > 1.0
    assert rows[-1][1]["contact"] == 0.0
    v = s.velocities()
    left = s.spec.x[:, 0] < 0.012
    assert v[left, 0].mean() < -40.0 and v[~left, 0].mean() > 40.0  # rebounded


def rigid_on_block(free=True, v=-20.0):
    """A rigid disc (radius 4 mm, 0.1 g: lighter than the 0.35 g block) falling on a free glass block."""
    imp = {"type": "disc", "name": "ball", "center": [0.006, 0.016], "radius": 0.004}
    if free:
        imp.update(mass=1e-4, velocity=[0.0, v])
    else:
        imp["velocity_history"] = [[0.0, 0.0, v], [20e-6, 0.0, v], [21e-6, 0.0, 0.0]]
    return schema.validate(
        {
            "name": "ball_on_block",
            "geometry": {"shapes": [{"type": "rectangle", "x": [0.0, 0.012], "y": [0.0, 0.012]}]},
            "lattice": {"dx": 0.001},
            "horizon": {"m": 3},
            "material": dict(GLASS),
            "impactors": [imp],
            "time": {"t_end": 60e-6},
        }
    )


def test_rigid_impactor_momentum_and_energy():
    """A free rigid disc strikes a free elastic block and rebounds: the momentum of block and
    disc is conserved to round-off, the balance closes within 0.5 %, and the disc's contact
    force history, positions and the summary agree."""
    sim = Simulation.from_scene(rigid_on_block())
    s = sim.solver
    imp = s.terms[-1]
    p0 = momentum(s)
    e0 = s.energies()
    assert e0["external_work"] == pytest.approx(0.5 * 1e-4 * 20.0**2, rel=1e-12)  # its kinetic energy at t = 0
    for _ in range(30):
        sim.step(int(round(2e-6 / s.dt)))
        e = s.energies()
        assert np.abs(momentum(s) - p0).max() < 1e-12 * 1e-4 * 20.0
        assert abs(held(e) - e["external_work"]) < 5e-3 * e["external_work"]
    summ = imp.summary()["impactors"][0]
    assert summ["contact_start"] is not None and summ["peak_force"] > 0
    assert imp.V[0, 1] > 0  # it rebounded
    assert 0 < summ["restitution"] <= 1.0 + 1e-9
    # the block took the momentum the disc lost
    vb = (s.velocities() * s.spec.vol[:, None]).sum(axis=0) * s.rho
    assert vb[1] == pytest.approx(1e-4 * (-20.0 - imp.V[0, 1]), rel=1e-9)


def test_prescribed_impactor_books_its_work():
    """A prescribed impactor pushes at 20 m/s for 20 us and stops: the work it books as external
    work equals the energy the block holds (0.5 %)."""
    sim = Simulation.from_scene(rigid_on_block(free=False))
    s = sim.solver
    sim.run(40e-6)
    e = s.energies()
    assert e["external_work"] > 0 and e["impactor_kinetic"] == 0.0
    assert abs(held(e) - e["external_work"]) < 5e-3 * e["external_work"]
    assert s.terms[-1].X[0, 1] == pytest.approx(0.016 - 20.0 * 20.5e-6, rel=1e-6)  # the prescribed path


@pytest.mark.slow
def test_bar_on_a_rigid_wall_contact_time():
    """A bar (80 x 20 mm, uniaxial strain: v_y = 0) hits a fixed rigid wall at 5 m/s: the contact
    lasts 2 L / c with c = sqrt((lambda + 2 mu)/rho) within 5 % (measured 3.8 % longer at
    L = 160 dx, falling with L / dx: 13 % at 40 dx, 6.5 % at 80 dx), it rebounds with a
    coefficient of restitution above 0.99, and the balance closes within 0.5 %."""
    L, H, dx, E, nu, rho = 0.08, 0.02, 0.0005, 70e9, 0.25, 2700.0
    sc = schema.validate(
        {
            "name": "bar",
            "geometry": {"shapes": [{"type": "rectangle", "x": [0.0, L], "y": [0.0, H]}]},
            "lattice": {"dx": dx},
            "horizon": {"m": 3},
            "material": {"E": E, "nu": nu, "rho": rho, "G_c": 1e9, "plane": "strain", "thickness": dx},
            "initial": [{"type": "velocity", "region": {"type": "all"}, "value": [5.0, 0.0]}],
            "boundary": [{"type": "velocity", "region": {"type": "all"}, "components": ["y"], "value": 0.0}],
            "impactors": [
                {
                    "type": "rectangle",
                    "name": "wall",
                    "center": [L - 0.03 * dx + 0.01, H / 2],
                    "size": [0.02, 4 * H],
                    "velocity_history": [[0.0, 0.0, 0.0]],
                }
            ],
            "time": {"t_end": 45e-6},
        }
    )
    sim = Simulation.from_scene(sc)
    s = sim.solver
    sim.run(45e-6)
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    c = math.sqrt((lam + E / (1 + nu)) / rho)
    summ = s.terms[-1].summary()["impactors"][0]
    T = summ["contact_end"] - summ["contact_start"] + s.dt
    assert T == pytest.approx(2 * L / c, rel=0.05)
    vx = s.velocities()[:, 0].mean()
    assert -vx / 5.0 > 0.99
    e = s.energies()
    assert abs(held(e) - e["external_work"]) < 5e-3 * e["external_work"]


# --------------------------------------------------------------------------- no contact, no change


def test_contact_that_never_happens_changes_nothing():
    """A notched plate under tension with contact on (its notch faces never come within d_c)
    and a far-away impactor: bitwise the same state as without them."""
    base = {
        "name": "plate",
        "geometry": {
            "shapes": [{"type": "rectangle", "x": [0.0, 0.02], "y": [0.0, 0.02]}],
            "cracks": [{"from": [-0.001, 0.0101], "to": [0.008, 0.0101]}],
        },
        "lattice": {"dx": 0.001},
        "horizon": {"m": 3},
        "material": {"E": 30e9, "nu": 0.2, "rho": 2400.0, "G_c": 10.0, "plane": "strain", "thickness": 0.001},
        "boundary": [
            {"type": "velocity", "region": {"y": [0.0195, None]}, "components": ["y"], "value": 2.0},
            {"type": "velocity", "region": {"y": [None, 0.0005]}, "components": ["y"], "value": -2.0},
        ],
        "time": {"t_end": 1e-5, "dt": 5e-8},
    }
    runs = []
    for extra in (
        {},
        {
            "contact": {"mu": 0.3},
            "impactors": [{"type": "disc", "center": [0.2, 0.2], "radius": 0.01, "mass": 1.0, "velocity": [0, 0]}],
        },
    ):
        sc = schema.validate({**copy.deepcopy(base), **extra})
        sim = Simulation.from_scene(sc)
        sim.step(150)
        d = sim.solver.get_state()
        runs.append({k: d[k] for k in ("u", "v", "acc", "state", "diss", "work")})
    for k in runs[0]:
        assert runs[0][k].tobytes() == runs[1][k].tobytes(), k


def test_checkpoint_continues_bitwise():
    """get_state / set_state of a run with contact and an impactor continues bitwise."""
    sc = rigid_on_block()
    a = Simulation.from_scene(sc)
    a.step(200)
    st = a.solver.get_state()
    a.step(150)
    b = Simulation.from_scene(sc)
    b.solver.set_state(st)
    b.step(150)
    for k in ("u", "v"):
        assert a.solver.get_state()[k].tobytes() == b.solver.get_state()[k].tobytes()
    np.testing.assert_array_equal(a.solver.terms[-1].X, b.solver.terms[-1].X)
    np.testing.assert_array_equal(a.solver.terms[-1].V, b.solver.terms[-1].V)


# --------------------------------------------------------------------------- shapes


def test_impactor_distance_closed_forms():
    """The kernel's signed distance of a disc and a rectangle against the closed forms
    |x - c| - R and the box distance (outside: the length of max(|q| - b, 0); inside:
    max(|q| - b) < 0)."""
    sc = copy.deepcopy(rigid_on_block())
    sc["impactors"].append(
        {"type": "rectangle", "center": [0.03, 0.006], "size": [0.008, 0.004], "mass": 1.0, "velocity": [0.0, 0.0]}
    )
    s = Simulation.from_scene(schema.validate(sc)).solver
    imp = s.terms[-1]
    import taichi as ti

    pts = np.random.default_rng(1).uniform([-0.01, -0.01], [0.05, 0.03], (500, 2))
    fld = ti.Vector.field(2, ti.f64, len(pts))
    fld.from_numpy(pts)
    out = ti.field(ti.f64, (2, len(pts)))

    @ti.kernel
    def probe():
        for q, p in out:
            d, _ = imp._sdf(q, fld[p])
            out[q, p] = d

    probe()
    got = out.to_numpy()
    disc = np.linalg.norm(pts - [0.006, 0.016], axis=1) - 0.004
    q = np.abs(pts - [0.03, 0.006]) - [0.004, 0.002]
    box = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    np.testing.assert_allclose(got[0], disc, atol=1e-15)
    np.testing.assert_allclose(got[1], box, atol=1e-15)


# --------------------------------------------------------------------------- input


@pytest.mark.parametrize(
    "patch, key",
    [
        ({"impactors": [{"type": "disc", "center": [0.006, 0.03], "radius": 0.004, "mass": -1.0}]}, "mass"),
        ({"impactors": [{"type": "disc", "center": [0.006, 0.03], "radius": 0.004, "mas": 1.0}]}, "mas"),
        ({"impactors": [{"type": "disc", "center": [0.006, 0.03], "radius": 0.004}]}, "impactors[0].mass"),
        ({"impactors": [{"type": "disc", "center": [0.006, 0.008], "radius": 0.004, "mass": 1.0}]}, "center"),
        ({"contact": {"distance": 0.0012}}, "contact.distance"),
        ({"contact": {"stifness": 0.2}}, "contact.stifness"),
        (
            {
                "impactors": [
                    {
                        "type": "polygon",
                        "center": [0, 0.03],
                        "mass": 1.0,
                        "vertices": [[0, 0.02], [0.01, 0.03], [0, 0.03], [0.01, 0.02]],
                    }
                ]
            },
            "vertices",
        ),
    ],
)
def test_bad_contact_input_exits_2_naming_the_key(tmp_path, capsys, patch, key):
    import yaml

    raw = {
        "name": "bad",
        "geometry": {"shapes": [{"type": "rectangle", "x": [0.0, 0.012], "y": [0.0, 0.012]}]},
        "lattice": {"dx": 0.001},
        "horizon": {"m": 3},
        "material": dict(GLASS),
        "time": {"t_end": 1e-6},
        **patch,
    }
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    out = tmp_path / "out"
    assert cli.main(["scene", str(path), "--out", str(out), "--no-render", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert key in err and ("Fix" in err or "move" in err), err
    assert not out.exists() or not any(out.iterdir())


def test_overlap_at_t0_is_refused_before_any_work():
    sc = rigid_on_block()
    sc["impactors"][0]["center"] = [0.006, 0.013]
    with pytest.raises(SceneError, match="overlaps the specimen"):
        build_specimen(sc)


def test_friction_is_booked():
    """Two discs meeting off-centre with Coulomb friction (mu = 0.5): friction dissipates energy
    (booked, > 0) and the balance with it closes within 0.5 %; momentum stays conserved."""
    sc = two_discs(contact={"mu": 0.5})
    sc["initial"][1]["value"] = [-50.0, 0.0]
    sc["geometry"]["shapes"][1]["center"] = [0.0235, 0.008]
    sc["initial"][1]["region"]["center"] = [0.0235, 0.008]
    sc = schema.validate(sc)
    sim = Simulation.from_scene(sc)
    s = sim.solver
    p0 = momentum(s)
    for k in range(18):
        sim.run((k + 1) * 5e-6)
        e = s.energies()  # the closest approach is tracked at each call
    assert s.terms[0].closest_min < 1.0  # they touched
    assert e["friction"] > 1e-3 * e["external_work"]
    assert abs(held(e) - e["external_work"]) < 5e-3 * e["external_work"]
    assert np.abs(momentum(s) - p0).max() < 1e-12 * s.rho * s.spec.vol.sum() * 50.0
