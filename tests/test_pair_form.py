"""The bond-pair term where k_t < 0: the stretch form (docs/theory.md, "The stretch form above nu = 1/4").

Above nu = 1/4 (plane strain; 1/3 in plane stress) the paper's rotation form of the bond-pair
term needs k_t < 0, and then a particle's pair energy 1/2 k_t (S0 S2 - S1^2) is negative for
any non-uniform rotation of its bonds: on a damaged family nothing outweighs it and the
energy is unbounded below. The stretch form (same energy for every homogeneous strain of a
full family) is non-negative on every family. These tests measure both claims and that the
forces stay the exact gradient of the energy, intact and damaged.
"""

import numpy as np
import pytest
from helpers import fd_forces, scene

from cbpd_taichi.material import Material, nu_stable_max
from cbpd_taichi.solver import Solver
from cbpd_taichi.specimen import build_specimen

PATCH7 = [{"type": "rectangle", "x": [0, 0.007], "y": [0, 0.007]}]


def patch(shapes=PATCH7, **over):
    return build_specimen(scene(geometry__shapes=shapes, **over))


def damage_bonds(spec, s, frac, seed):
    """Break a random fraction of the (undirected) bonds, both directions at once."""
    fam = spec.family
    rng = np.random.default_rng(seed)
    st = s.state.bond.to_numpy()
    i = fam.rows()
    cut = (rng.random(fam.n_bonds) < frac) & (i < fam.col)
    cut[fam.rev[cut]] = True
    st[: fam.n_bonds][cut] = 0
    s.state.bond.from_numpy(st)
    return cut


def strain_energy(s, u):
    s.set_displacement(u)
    s.compute_forces()
    return s.energies()["strain"]


def rotation(deg):
    c, sn = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -sn], [sn, c]])


@pytest.mark.parametrize("nu, pair", [(0.3, "stretch"), (0.45, "stretch"), (0.2, "rotation")])
def test_auto_pair_form_follows_the_sign_of_k_t(nu, pair):
    m = Material(E=190e9, nu=nu, rho=8000, thickness=1e-3, delta=3e-3, dx=1e-3, G_c=1.0)
    assert m.pair == pair and (m.k_t < 0) == (pair == "stretch")
    eff = m.effective()  # lattice calibration: C11 and C12 exact in either form
    assert eff["nu_eff"] == pytest.approx(nu, abs=1e-12)
    assert eff["E_eff"] == pytest.approx(190e9, rel=1e-12)


@pytest.mark.parametrize("damaged", [False, True])
@pytest.mark.parametrize("deg", [0.0, 40.0])
def test_stretch_form_forces_are_gradient_of_energy(damaged, deg):
    spec = patch(material__nu=0.3)
    assert spec.material.pair == "stretch"
    s = Solver(spec, 1e-8)
    if damaged:
        damage_bonds(spec, s, 0.4, seed=5)
    rng = np.random.default_rng(0)
    x = spec.x - spec.x.mean(axis=0)
    u = x @ rotation(deg).T - x + 2e-6 * rng.standard_normal(x.shape)
    s.set_displacement(u)
    F = s.compute_forces() * spec.vol[:, None]  # [N]
    fd = fd_forces(s, u)
    assert np.abs(F).max() > 0
    assert np.abs(F - fd).max() / np.abs(fd).max() <= 1e-6
    # no net force or torque
    xd = spec.x + u
    scale = np.abs(F).max() * spec.n
    assert np.abs(F.sum(axis=0)).max() <= 1e-10 * scale
    assert abs(np.sum(xd[:, 0] * F[:, 1] - xd[:, 1] * F[:, 0])) <= 1e-10 * scale * np.abs(xd).max()


def rotation_material(m):
    """The same material with the paper's rotation form of the bond-pair term."""
    keys = ("E", "nu", "rho", "thickness", "delta", "dx", "lattice", "family_rule", "plane", "G_c")
    return Material(**{k: getattr(m, k) for k in keys}, pair_term="rotation", nu_check=False)


@pytest.mark.parametrize("nu", [0.3, 0.45])
def test_stretch_form_energy_is_non_negative_on_damaged_families(nu):
    """Every particle's energy density is >= 0 for random displacements on randomly
    damaged families."""
    spec = patch(material__nu=nu)
    s = Solver(spec, 1e-8)
    worst = np.inf
    for seed in range(6):
        s.reset_state()
        damage_bonds(spec, s, 0.5, seed)
        s.set_displacement(1e-6 * np.random.default_rng(100 + seed).standard_normal((spec.n, 2)))
        W = s.strain_energy_density()
        worst = min(worst, (W / np.abs(W).max()).min())
    assert worst >= -1e-12


def test_rotation_form_with_negative_k_t_has_negative_energy_on_a_damaged_family():
    """The mechanism of the instability: a particle left with two collinear bonds, moved
    across them, rotates both bonds oppositely while stretching them only to second order.
    With k_t < 0 the rotation form's energy of the whole body is then negative (unbounded
    below as the motion grows); the stretch form's is positive."""
    energies = {}
    for form in ("stretch", "rotation"):
        spec = patch(material__nu=0.3)
        if form == "rotation":
            spec.material = rotation_material(spec.material)
        s = Solver(spec, 1e-8)
        fam = spec.family
        c = int(np.argmin(np.linalg.norm(spec.x - spec.x.mean(axis=0), axis=1)))
        st = s.state.bond.to_numpy()
        bonds = np.arange(fam.row_ptr[c], fam.row_ptr[c + 1])
        xi = spec.x[fam.col[bonds]] - spec.x[c]
        keep = (np.abs(xi[:, 1]) < 1e-9) & (np.abs(np.abs(xi[:, 0]) - spec.dx) < 1e-9)
        assert keep.sum() == 2
        cut = bonds[~keep]
        st[cut] = 0
        st[fam.rev[cut]] = 0
        s.state.bond.from_numpy(st)
        u = np.zeros((spec.n, 2))
        u[c, 1] = 0.05 * spec.dx
        energies[form] = strain_energy(s, u)
    assert energies["stretch"] > 0
    assert energies["rotation"] < 0


def test_pair_forms_store_the_same_energy_in_homogeneous_strain():
    """Interior particle, homogeneous strain: both forms (each calibrated on the lattice)
    store the same energy for pure dilatation and uniaxial strain (C11, C12 exact)."""
    spec = patch(shapes=[{"type": "rectangle", "x": [0, 0.015], "y": [0, 0.015]}], material__nu=0.3)
    centre = np.argmin(np.linalg.norm(spec.x - spec.x.mean(axis=0), axis=1))
    mats = {}
    for pt in ("auto", "rotation"):
        sp = patch(
            shapes=[{"type": "rectangle", "x": [0, 0.015], "y": [0, 0.015]}], material__nu=0.3, material__pair_term=pt
        )
        mats[pt] = Solver(sp, 1e-8)
    for eps in (np.array([[1e-4, 0], [0, 1e-4]]), np.array([[1e-4, 0], [0, 0]])):
        W = {}
        for pt, s in mats.items():
            s.set_displacement(spec.x @ eps.T)
            W[pt] = s.strain_energy_density()[centre]
        m = spec.material
        lam = m.E * m.nu / ((1 + m.nu) * (1 - 2 * m.nu))
        mu = m.E / (2 * (1 + m.nu))
        exact = 0.5 * lam * np.trace(eps) ** 2 + mu * np.sum(eps * eps)
        assert W["auto"] == pytest.approx(exact, rel=2e-3)
        assert W["rotation"] == pytest.approx(exact, rel=2e-3)


@pytest.mark.parametrize("lattice", ["square", "hex"])
@pytest.mark.parametrize("plane", ["strain", "stress"])
@pytest.mark.parametrize("m", [1.5, 3, 6])
def test_stretch_form_is_stable_for_every_nu(lattice, plane, m):
    """Bloch scan: with pair_term auto the periodic lattice is stable to nu = 0.499 at
    least (the rotation form: 0.341 on the square m = 3 lattice)."""
    assert nu_stable_max(lattice, 1e-3, m * 1e-3, "partial_area", plane, "lattice", n_k=20, pair_term="auto") >= 0.499


@pytest.mark.parametrize("pair_term", ["auto", "rotation"])
def test_breaking_run_at_nu_03_closes_its_energy_balance(pair_term):
    """nu = 0.3 (k_t < 0), a patch bursting under a radial velocity field (10 m/s at
    10 mm): with the stretch form (auto) the run fractures most bonds, books a third of
    the energy as dissipated and closes its balance to 1e-4 (measured); the rotation form
    at the same nu creates energy (negative strain and dissipated energy, balance error
    about 1000 x the input), the failure this form fixes."""
    spec = patch(
        shapes=[{"type": "rectangle", "x": [0, 0.02], "y": [0, 0.02]}],
        material__nu=0.3,
        material__G_c=50.0,
        material__E=30e9,
        material__pair_term=pair_term,
    )
    spec.material.nu_check = False
    s = Solver(spec, 0.8 * spec.material.stable_dt())
    s.set_velocity(10.0 * (spec.x - spec.x.mean(axis=0)) / 0.01)
    s.compute_forces()
    e0 = s.energies()
    total0 = e0["kinetic"] + e0["strain"]
    s.step(2000)
    e = s.energies()
    error = abs(e["kinetic"] + e["strain"] + e["dissipated"] - total0) / total0
    assert e["broken_bonds"] > 0.5 * spec.family.n_bonds / 2  # it really fractures
    if pair_term == "auto":
        assert e["dissipated"] > 0.3 * total0 and e["strain"] >= 0
        assert error <= 1e-3
    else:
        assert error > 0.5


@pytest.mark.parametrize("nu", [0.2, 0.3])
def test_failure_energy_of_a_bond_is_what_its_removal_releases(nu):
    """material.bond_energy: released (default): the failure test's energy of the most
    loaded bond, times beta V_i V_j, equals the drop of the body's strain energy when that
    bond (both directions) is removed, in the rotation (nu = 0.2) and stretch (nu = 0.3)
    forms, so that a crack dissipates w_c V_i V_j per bond it cuts (G_c per area). The
    paper's Eq. 39 (bond_energy: eq39) counts half of the pair terms."""
    spec = patch(material__nu=nu)
    fam = spec.family
    energies = {}
    for rule in ("released", "eq39"):
        spec.material.bond_energy = rule
        s = Solver(spec, 1e-8)
        s.m.w_c = 1.0  # bond_energy_ratio() then returns the largest bond energy [J/m^6] per particle
        u = 2e-6 * np.random.default_rng(11).standard_normal((spec.n, 2))
        s.set_displacement(u)
        r = s.bond_energy_ratio()
        p = int(np.argmax(r))
        e0 = strain_energy(s, u)
        drops = []
        for b in range(fam.row_ptr[p], fam.row_ptr[p + 1]):
            st = s.state.bond.to_numpy()
            st[[b, fam.rev[b]]] = 0
            s.state.bond.from_numpy(st)
            w = float(np.float32(fam.beta[b] * spec.vol[fam.col[b]]))
            drops.append((e0 - strain_energy(s, u)) / (w * spec.vol[p]))
            st[[b, fam.rev[b]]] = 1
            s.state.bond.from_numpy(st)
        energies[rule] = (r[p], np.array(drops))
    top, drops = energies["released"]
    assert np.min(np.abs(drops / top - 1)) < 1e-6  # one of p's bonds releases exactly its failure energy
    assert drops.max() == pytest.approx(top, rel=1e-6)
    # eq39 counts only half of the pair terms: a different (here lower) failure energy
    assert abs(energies["eq39"][0] / top - 1) > 1e-3
