"""Verification against fracture mechanics (issue 11, item 3): four checks of the model
against closed forms, written to DIR/report.md with tables and PNG figures.

    python tools/verify.py [--out DIR] [--quick] [--only NAME ...] [--report-only] [--arch cpu]
                           [--precision f64]
    python tools/verify.py --studies DIR [--quick] [--study NAME ...]

``--studies DIR`` runs the convergence studies of section 6 instead (``STUDY_RUNS``), each by its
own tool with its runs in DIR/<study>: in full the studies behind the committed reports in
docs/verification (minutes to an hour each), with ``--quick`` a smoke test of each tool that
has one (two coarse runs; its report written to DIR/<study>.md, the committed one untouched).

1. **separation energy**: a bar pulled apart across one plane dissipates G_c h W (with a
   single-bond diagnostic: the energy a break releases over its criterion energy);
2. **LEFM initiation**: an edge-cracked plate (ADR equilibrium) starts cracking where the
   handbook K_I = sigma sqrt(pi a) F(a/W) (Tada's single-edge-notch F) reaches K_Ic;
3. **dynamic propagation**: a crack in a pre-stretched strip under fixed grips runs at a
   steady speed, compared with the energy-balance prediction (Freund) and the strip's
   energy flux;
4. **energy conservation** of an undamaged plate over 10^4 steps after a pulse.

Each runs for CBPD at nu = 0.2 and nu = 0.3 (plane strain) and for standard bond-based PD
(nu = 1/4). One material throughout, concrete-like: E = 30 GPa, rho = 2400 kg/m^3,
G_c = 100 J/m^2, thickness 1 mm, square lattice, horizon m = 3, partial-area families.
Units are SI everywhere (m, s, Pa, J). The set-ups and the reasons for them are in the
docstrings of the check functions and in the report. ``--quick`` runs the small variants
that tests/test_verification.py asserts (about a minute and a half); the full run takes
about 8 minutes on 2 cores. ``--report-only`` rewrites the report from DIR/results.json.
The functions are importable (the tests call them); only ``main`` starts Taichi.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

# ----------------------------------------------------------------------------- material

E_MOD = 30e9  # Young's modulus [Pa]
RHO = 2400.0  # density [kg/m^3]
G_C = 100.0  # critical energy release rate [J/m^2]
THICK = 1e-3  # thickness h [m]
M = 3  # horizon delta = M dx
KINDS = ("cbpd_nu0.2", "cbpd_nu0.3", "bond_based")
LABEL = {"cbpd_nu0.2": "CBPD, nu = 0.2", "cbpd_nu0.3": "CBPD, nu = 0.3", "bond_based": "bond-based (nu = 1/4)"}


def poisson(kind: str) -> float:
    return {"cbpd_nu0.2": 0.2, "cbpd_nu0.3": 0.3, "bond_based": 0.25}[kind]


def material(kind: str) -> dict:
    """The scene's ``material`` block (plane strain)."""
    if kind not in KINDS:
        raise ValueError(f"unknown material kind {kind!r}; use one of {KINDS}")
    d = {"E": E_MOD, "rho": RHO, "G_c": G_C, "plane": "strain", "thickness": THICK}
    if kind == "bond_based":
        d["model"] = "bond_based"
    else:
        d.update(model="cbpd", nu=poisson(kind))
    return d


def elastic(kind: str) -> dict:
    """Plane-strain constants [Pa] and wave speeds [m/s] of the target continuum."""
    nu = poisson(kind)
    lam = E_MOD * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E_MOD / (2 * (1 + nu))
    c11 = lam + 2 * mu
    cs, cp = math.sqrt(mu / RHO), math.sqrt(c11 / RHO)
    return {
        "nu": nu,
        "lam": lam,
        "mu": mu,
        "C11": c11,
        "E_prime": E_MOD / (1 - nu * nu),
        "K_Ic": math.sqrt(G_C * E_MOD / (1 - nu * nu)),
        "c_s": cs,
        "c_p": cp,
        "c_R": rayleigh_speed(cs, cp),
    }


def rayleigh_speed(cs: float, cp: float) -> float:
    """Root c in (0, c_s) of the Rayleigh equation (2 - x^2)^2 = 4 sqrt(1 - x^2) sqrt(1 - k^2 x^2),
    x = c / c_s, k = c_s / c_p [m/s]."""
    from scipy.optimize import brentq

    k = cs / cp

    def f(x):
        return (2 - x * x) ** 2 - 4 * math.sqrt(1 - x * x) * math.sqrt(1 - k * k * x * x)

    return brentq(f, 0.5, 1 - 1e-12, xtol=1e-14) * cs


def tada_sen_F(a_over_w: float) -> float:
    """Tada's geometry factor of a single-edge-notched strip in uniform remote tension
    (no bending constraint), K_I = sigma sqrt(pi a) F(a/W); within 0.5 % for any a/W
    (Tada, Paris & Irwin, The Stress Analysis of Cracks Handbook, 2.10)."""
    r = a_over_w
    b = math.pi * r / 2
    return math.sqrt(math.tan(b) / b) * (0.752 + 2.02 * r + 0.37 * (1 - math.sin(b)) ** 3) / math.cos(b)


def _validate(scene: dict) -> dict:
    from cbpd_taichi import schema

    return schema.validate(scene, "<verify>")


def _explicit(scene: dict):
    import cbpd_taichi as cb

    return cb.Simulation.from_scene(_validate(scene))


def _adr(scene: dict):
    """A simulation for adaptive dynamic relaxation: fictitious step 1 (as ``run.prepare``
    does for ``time.solver: adr``; the stable explicit step does not apply)."""
    import cbpd_taichi as cb
    from cbpd_taichi.specimen import build_specimen

    return cb.Simulation(build_specimen(_validate(scene)), 1.0)


def _finite(e: dict) -> bool:
    return all(math.isfinite(e[k]) for k in ("kinetic", "strain", "dissipated", "external_work"))


# ----------------------------------------------------------------------------- 1. separation


def separation_scene(
    kind: str,
    *,
    dx: float = 1e-3,
    width: float = 0.12,
    front_speed: float = 100.0,
    v0: float = 0.05,
    ramp: float = 20e-6,
    safety: float = 0.8,
) -> dict:
    """A bar x in [-(2M) dx, (2M) dx] (the pull direction), y in [0, width] [m].

    * Breakable band |x| < (M + 1/4) dx: every bond crossing the plane x = 0 has both ends in
      it; outside it ``no_fail``. No other plane can be cut through (a plane at x != 0 has
      crossing bonds with an end outside the band), so the bar can only separate at x = 0.
    * Grips: the M columns on each side outside the band (a full horizon deep, so the band
      particles keep full families) move rigidly apart in x (y free), row by row, at
      v(y) = v0 / (1 + y / l) with l = front_speed * t0, t0 the estimated time at which the
      first row reaches its critical opening. The row at y then fails at about
      t0 (1 + y / l): the crack front crosses the bar at about ``front_speed`` instead of
      running dynamically through a uniformly stretched ligament (which dissipates 20-45 %
      more through the overshoot of bonds breaking in a running crack). Velocities ramp up
      over ``ramp`` seconds.
    """
    nrow = int(round(width / dx))
    half_band = (M + 0.25) * dx
    half = 2 * M * dx
    from cbpd_taichi.material import Material

    mat_d = material(kind)
    mat = Material(
        E=E_MOD, nu=mat_d.get("nu"), rho=RHO, thickness=THICK, delta=M * dx, dx=dx, G_c=G_C, model=mat_d["model"]
    )
    # critical stretch of the longest bond (stretch part of the criterion), strain between
    # the innermost grip columns at +-(M + 1/2) dx: the half-opening at first failure
    s_c = math.sqrt(2 * mat.w_c / (mat.c_n * M * dx))
    t0 = s_c * (M + 0.5) * dx / v0 + 0.5 * ramp
    ell = front_speed * t0
    bcs = []
    for k in range(nrow):
        y = (k + 0.5) * dx
        vk = v0 / (1 + y / ell)
        for sgn in (-1.0, 1.0):
            xr = [None, -half_band] if sgn < 0 else [half_band, None]
            bcs.append(
                {
                    "type": "velocity",
                    "components": ["x"],
                    "value": sgn * vk,
                    "region": {"type": "rectangle", "x": xr, "y": [(k + 0.1) * dx, (k + 0.9) * dx]},
                    "time": {"type": "ramp", "t1": ramp},
                }
            )
    bcs += [
        {"type": "no_fail", "region": {"type": "rectangle", "x": [None, -half_band]}},
        {"type": "no_fail", "region": {"type": "rectangle", "x": [half_band, None]}},
    ]
    t_end = t0 * (1 + width / ell) * 1.5 + 50e-6
    return {
        "name": f"separation_{kind}",
        "geometry": {"shapes": [{"type": "rectangle", "x": [-half, half], "y": [0.0, width]}]},
        "lattice": {"type": "square", "dx": dx},
        "horizon": {"m": M},
        "material": material(kind),
        "boundary": bcs,
        "time": {"t_end": t_end, "safety": safety},
    }


def separation(
    kind: str,
    *,
    dx: float = 1e-3,
    width: float = 0.12,
    front_speed: float = 100.0,
    safety: float = 0.8,
    sample_every: int = 50,
) -> dict:
    """Pull the bar of :func:`separation_scene` apart; the dissipated energy once every bond
    crossing x = 0 is broken (plus a settling time of 20 % and 20 us), over G_c h W.

    Also reported: the lattice's own crossing-bond energy sum_crossing w_c V_i V_j beta over
    G_c h W (what a perfect single-plane separation with every bond at exactly w_c would
    dissipate on this lattice: the surface effect of PD at the two free edges), the energy
    released per broken bond over its criterion value w_c V_i V_j beta, the number of
    broken bonds that do not cross the plane, the crack-front speed and the energy
    balance (W_ext - K - U - D) / W_ext."""
    t_wall = time.time()
    scene = separation_scene(kind, dx=dx, width=width, front_speed=front_speed, safety=safety)
    sim = _explicit(scene)
    spec = sim.spec
    fam = spec.family
    i, j = fam.rows(), fam.col
    x = spec.x
    first = i < j
    cross = (x[i, 0] * x[j, 0] < 0) & first
    e_bond = spec.material.w_c * fam.beta * spec.vol[i] * spec.vol[j]  # criterion energy of a bond [J]
    g_ref = G_C * THICK * width
    n_cross = int(cross.sum())
    hist = {"t": [], "dissipated": [], "cut_fraction": []}
    t_sep = None
    status = "ok"
    t_end = scene["time"]["t_end"]
    while True:
        sim.step(sample_every)
        e = sim.energies()
        if not _finite(e) or e["strain"] > 1e3 * max(e["external_work"], 1e-30):
            status = "diverged"
            break
        broken = ~sim.bond_state()
        frac = float((broken & cross).sum()) / n_cross
        hist["t"].append(sim.t)
        hist["dissipated"].append(e["dissipated"] / g_ref)
        hist["cut_fraction"].append(frac)
        if t_sep is None and frac >= 1.0:
            t_sep = sim.t
        if t_sep is not None and sim.t > 1.2 * t_sep + 20e-6:
            break
        if t_sep is None and sim.t > t_end:
            status = "not separated"
            break
    broken = ~sim.bond_state()
    e = sim.energies()
    t = np.array(hist["t"])
    f = np.array(hist["cut_fraction"])
    front = float("nan")
    if (f >= 0.9).any() and (f >= 0.1).any():
        t10, t90 = t[np.argmax(f >= 0.1)], t[np.argmax(f >= 0.9)]
        if t90 > t10:
            front = 0.8 * width / (t90 - t10)
    released = float(e_bond[broken & first].sum())
    return {
        "kind": kind,
        "dx": dx,
        "width": width,
        "safety": safety,
        "dt": sim.dt,
        "n": spec.n,
        "status": status,
        "ratio": e["dissipated"] / g_ref,
        "crossing_sum_ratio": float(e_bond[cross].sum()) / g_ref,
        "released_over_criterion": e["dissipated"] / released if released > 0 else float("nan"),
        "broken_crossing": int((broken & cross).sum()),
        "n_crossing": n_cross,
        "broken_other": int((broken & first & ~cross).sum()),
        "other_criterion_ratio": float(e_bond[broken & first & ~cross].sum()) / g_ref,
        "front_speed": front,
        "t_separated": t_sep,
        "steps": sim.solver.n_steps,
        "balance": (e["external_work"] - e["kinetic"] - e["strain"] - e["dissipated"]) / e["external_work"]
        if e["external_work"] > 0
        else float("nan"),
        "wall_s": time.time() - t_wall,
        "history": hist,
    }


def bond_release(kind: str, *, eps: float = 1e-3, dx: float = 1e-3) -> dict:
    """What one bond's break takes out of the strain energy, over its criterion energy.

    A 15 x 15 mm patch under a homogeneous uniaxial stress (eps_xx = eps, eps_yy =
    -nu / (1 - nu) eps, plane strain); for each bond b of the central particle p: its
    criterion energy w_b V_p V_j beta, read from ``Solver.bond_energy_ratio`` with every other
    bond of p made unbreakable (state 3, so that p's largest ratio is b's), and the drop of
    the total strain energy when b is removed (both directions, state 0). Bond-based PD gives
    1; a ratio above 1 means a crack dissipates more than the G_c that w_c was calibrated
    on. The solver's bond-state codes (0 broken, 1 intact, 3 unbreakable) are documented in
    the Solver's docstring. Returned: the ratio for the bond with the largest w_b / w_c
    (the first to break under this stress) and for the family (sum of released over sum of
    criterion energies; single ratios are meaningless where a criterion energy is near zero,
    which the pair part with k_t < 0 allows)."""
    sim = _explicit(plate_scene(kind, dx=dx, lx=0.015, ly=0.015))
    spec, sol = sim.spec, sim.solver
    fam = spec.family
    x = spec.x - spec.x.mean(axis=0)
    nu = poisson(kind)
    sol.set_displacement(np.stack([eps * x[:, 0], -nu / (1 - nu) * eps * x[:, 1]], axis=1))
    c = int(np.argmin(np.hypot(x[:, 0], x[:, 1])))
    own = np.arange(fam.row_ptr[c], fam.row_ptr[c + 1])
    st0 = sol.state.bond.to_numpy()
    sol.geometry_pass()
    u0 = sim.energies()["strain"]
    w_c = spec.material.w_c
    released, crit, orient, r_b = [], [], [], []
    for b in own:
        j = int(fam.col[b])
        st = st0.copy()
        st[own[st0[own] == 1]] = 3
        st[b] = 1
        sol.state.bond.from_numpy(st)
        ratio = float(sol.bond_energy_ratio()[c])
        e_crit = ratio * w_c * spec.vol[c] * spec.vol[j] * fam.beta[b]
        st = st0.copy()
        st[b] = st[fam.rev[b]] = 0
        sol.state.bond.from_numpy(st)
        sol.geometry_pass()
        released.append(u0 - sim.energies()["strain"])
        crit.append(e_crit)
        r_b.append(ratio)
        orient.append(np.round((spec.x[j] - spec.x[c]) / dx, 3).tolist())
    sol.state.bond.from_numpy(st0)
    rel, cr = np.array(released), np.array(crit)
    k = int(np.argmax(r_b))
    # bonds whose failure energy is not positive can never break (w_c > 0) and are left out:
    # bond_energy_ratio() reports them as 0, while with k_t < 0 their removal can release a
    # negative energy (their pair terms are negative)
    big = cr > 1e-3 * cr.max()
    return {
        "kind": kind,
        "eps": eps,
        "n_bonds": len(cr),
        "critical_bond": orient[k],
        "critical": float(rel[k] / cr[k]),
        "family": float(rel[big].sum() / cr[big].sum()),
        "max_single": float((rel[big] / cr[big]).max()),
        "min_single": float((rel[big] / cr[big]).min()),
        "released": rel.tolist(),
        "criterion": cr.tolist(),
        "bonds": orient,
    }


# ----------------------------------------------------------------------------- 2. LEFM initiation


def sent_scene(kind: str, *, dx: float, width: float, cracks: list, height: float, sigmas: list) -> dict:
    """Single-edge-notched plates side by side, plate k in x in [x_k, x_k + width],
    y in [0, height] [m], x_k = k (width + 2 delta + 2 dx) (the gap: no bond joins two
    plates), its crack from its left edge to (x_k + cracks[k], height/2) between two
    particle rows, uniform traction sigmas[k] [Pa] on its top and bottom rows (the ends free
    to rotate: Tada's loading), ramped in over the first 100 ADR steps. ADR."""
    pitch = width + 2 * M * dx + 2 * dx
    shapes, crk, bcs = [], [], []
    for k, (a, sg) in enumerate(zip(cracks, sigmas, strict=True)):
        x0 = k * pitch
        shapes.append({"type": "rectangle", "x": [x0, x0 + width], "y": [0.0, height]})
        crk.append({"from": [x0 - dx, height / 2], "to": [x0 + a, height / 2]})
        xr = [x0 - 0.5 * dx, x0 + width + 0.5 * dx]
        bcs += [
            {
                "type": "traction",
                "region": {"type": "rectangle", "x": xr, "y": [height - dx, None]},
                "value": [0.0, sg],
                "time": {"type": "ramp", "t1": 100.0},
            },
            {
                "type": "traction",
                "region": {"type": "rectangle", "x": xr, "y": [None, dx]},
                "value": [0.0, -sg],
                "time": {"type": "ramp", "t1": 100.0},
            },
        ]
    return {
        "name": f"sent_{kind}",
        "geometry": {"shapes": shapes, "cracks": crk},
        "lattice": {"type": "square", "dx": dx, "origin": [0.5 * dx, 0.5 * dx]},
        "horizon": {"m": M},
        "material": material(kind),
        "boundary": bcs,
        "time": {"solver": "adr", "t_end": 1.0, "adr_steps": 1},
    }


def sigma_lefm(kind: str, a: float, width: float) -> float:
    """Remote stress [Pa] at which K_I = sigma sqrt(pi a) F(a/W) reaches K_Ic = sqrt(G_c E')."""
    return elastic(kind)["K_Ic"] / (math.sqrt(math.pi * a) * tada_sen_F(a / width))


def lefm_initiation(
    kind: str,
    *,
    dx: float,
    width: float = 0.06,
    a_over_w: float = 0.3,
    h_over_w: float = 2.0,
    offsets=(0.125, 0.375, 0.625, 0.875),
    check_quadratic: bool = True,
    chunk: int = 100,
    tol: float = 1e-4,
    res_tol: float = 1e-5,
    max_steps: int = 20000,
) -> dict:
    """Initiation load of an edge crack against LEFM.

    For each tip offset f the crack length is a = (floor(a_over_w W / dx) + f) dx: the tip
    sits at the same place within a lattice cell at every resolution (a tip on a line
    through particles, or on a bond through a lattice point, would make which bonds the
    pre-crack cuts a matter of rounding). The plates (one per offset, side by side in one
    simulation, see :func:`sent_scene`) are brought to equilibrium by ADR (no bond breaks
    in ADR) at remote stresses sigma_ref = 0.9 sigma_LEFM(a); R = the largest bond energy /
    w_c (Solver.bond_energy_ratio) over a plate's particles within 2 delta of its tip. ADR
    runs in chunks until every plate's initiation load has changed by less than ``tol``
    over a chunk and the residual force norm is below ``res_tol`` x the applied one. The
    problem is linear elastic, so R is quadratic in the load and the initiation load, where
    R reaches 1, is sigma_ref / sqrt(R). ``check_quadratic`` adds a copy of the first plate
    at 1.2 sigma_ref, where R must be 1.44 times the first plate's. sigma_init /
    sigma_LEFM = K_Ic / K_I at initiation."""
    t_wall = time.time()
    height = h_over_w * width
    a_list = [(math.floor(a_over_w * width / dx + 1e-9) + f) * dx for f in offsets]
    s_lefm = [sigma_lefm(kind, a, width) for a in a_list]
    s_ref = [0.9 * s for s in s_lefm]
    if check_quadratic:
        a_list, s_ref = a_list + [a_list[0]], s_ref + [1.2 * s_ref[0]]
    sim = _adr(sent_scene(kind, dx=dx, width=width, cracks=a_list, height=height, sigmas=s_ref))
    x = sim.spec.x
    pitch = width + 2 * M * dx + 2 * dx
    plate = np.floor((x[:, 0] + M * dx) / pitch).astype(int)
    near, r_tip = [], []
    for k, a in enumerate(a_list):
        r = np.hypot(x[:, 0] - (k * pitch + a), x[:, 1] - height / 2)
        near.append((plate == k) & (r < 2 * M * dx))
        r_tip.append(r)
    fnorm = math.sqrt(float((sim.spec.bamp**2).sum()))
    prev, steps = None, 0
    while True:
        sim.solver.adr_step(chunk)
        steps += chunk
        R = sim.solver.bond_energy_ratio()
        res = sim.solver.residual()["free"] / fnorm
        rmax = np.array([R[nb].max() for nb in near])
        s_init = np.array(s_ref) / np.sqrt(rmax)
        if (prev is not None and np.all(np.abs(s_init / prev - 1) < tol) and res < res_tol) or steps >= max_steps:
            break
        prev = s_init
    rows = []
    for k, f in enumerate(offsets):
        own = plate == k
        kmax = np.flatnonzero(own)[np.argmax(R[own])]
        rows.append(
            {
                "f": f,
                "a": a_list[k],
                "a_over_w": a_list[k] / width,
                "sigma_lefm": s_lefm[k],
                "sigma_init": float(s_init[k]),
                "ratio": float(s_init[k] / s_lefm[k]),
                "global_max_at_tip": bool(r_tip[k][kmax] < 2 * M * dx),
            }
        )
    ratios = np.array([r["ratio"] for r in rows])
    return {
        "kind": kind,
        "dx": dx,
        "width": width,
        "height": height,
        "a_over_w": a_over_w,
        "n": int(len(x)),
        "n_plate": int((plate == 0).sum()),
        "rows": rows,
        "adr_steps": steps,
        "residual": res,
        "converged": steps < max_steps,
        "status": "ok" if steps < max_steps else "not converged",
        "quadratic": float(rmax[-1] / rmax[0] / 1.44) if check_quadratic else None,
        "mean_ratio": float(ratios.mean()),
        "min_ratio": float(ratios.min()),
        "max_ratio": float(ratios.max()),
        "wall_s": time.time() - t_wall,
    }


def break_bonds(sim) -> int:
    """Break every breakable bond whose energy exceeds w_c at the current displacement, by
    the explicit solver's own failure test (one step of length 0: nothing moves, the bonds
    the explicit solver would break at this state break, their energy booked as
    dissipated); then ADR restarts from rest. Returns the number of directed bonds broken.
    (ADR itself breaks no bond.) CBPD's test reads the sums of the last force pass, which ADR
    does not keep: ``compute_forces`` first stores those of the current displacement."""
    sv = sim.solver
    before = int(sv.bond_state().sum())
    sv.compute_forces()
    dt = sv.dt
    sv.dt = 0.0
    try:
        sv.step(1, fail=True)
    finally:
        sv.dt = dt
    sv.sums_stale()
    sv.adr.reset()
    return before - int(sv.bond_state().sum())


def lefm_growth(
    kind: str,
    *,
    dx: float,
    width: float = 0.06,
    a_over_w: float = 0.3,
    h_over_w: float = 2.0,
    offsets=(0.0, 0.25, 0.5, 0.75),
    growth: float = 2.0,
    step: float = 0.01,
    coarse: float = 0.04,
    lam_ref: float = 0.8,
    res_tol: float = 1e-4,
    chunk: int = 100,
    max_relax: int = 20000,
    max_levels: int = 80,
    max_cycles: int = 60,
    log=None,
) -> dict:
    """Growth load of an edge crack against LEFM: the remote stress at which the crack,
    loaded quasi-statically past damage onset, has grown by ``growth`` horizons.

    Plates as in :func:`lefm_initiation` (one per tip offset f, a = (floor(a_over_w W / dx)
    + f) dx, side by side in one simulation), plate k loaded by the uniform traction
    lam_k sigma_LEFM(a_k). Quasi-static incremental loading:

    1. ADR equilibrium at lam = ``lam_ref`` (below onset: linear), where each plate's
       onset lam_on,k = lam_ref / sqrt(R_k) (R: its largest bond energy / w_c); the
       displacement and load of each plate scaled to lam_on,k (exact: nothing has broken);
    2. each load level raises every plate still loaded by ``step`` (lam_k = lam_on,k +
       n step, n = 1, 2, ...), and then repeats: relax by ADR (the free residual below
       ``res_tol`` x the applied force norm), break every bond over its critical energy
       (:func:`break_bonds`) — until no bond breaks (the crack is stable at this load) or
       the plate's crack has grown by ``growth`` delta;
    3. the crack tip of a plate is the point x_tip of its crack line before which every
       bond crossing the line is broken (the smallest crossing point of its intact bonds
       that cross the line); it starts at the notch tip a (the pre-crack cuts the bonds
       crossing the notch). The growth load of a plate is lam at the first level at the
       end of which x_tip >= a + growth delta: the threshold lies in (lam - step, lam].
       That plate is then unloaded (traction 0) and no longer raised.
    4. to save levels, the ladder first climbs in steps of ``coarse``; when a plate first
       reaches its growth, the state of the level before is restored (a checkpoint) and the
       ladder goes on from there in steps of ``step`` (the bonds broken on the way up in
       coarse steps are those of the process zone, a few per plate).

    Under load control an edge crack in a strip is unstable in LEFM (K_I rises with a), so
    once the process zone has formed the crack runs through its 2 delta within one level:
    the growth load is the load at which propagation starts, which LEFM predicts as
    K_I(a) = K_Ic. ratio = lam at growth = sigma_growth / sigma_LEFM(a)."""
    t_wall = time.time()
    height = h_over_w * width
    delta = M * dx
    n0 = math.floor(a_over_w * width / dx + 1e-9)
    a_list = [(n0 + f) * dx for f in offsets]
    s_lefm = np.array([sigma_lefm(kind, a, width) for a in a_list])
    nk = len(a_list)
    sim = _adr(sent_scene(kind, dx=dx, width=width, cracks=a_list, height=height, sigmas=list(lam_ref * s_lefm)))
    sv, spec = sim.solver, sim.spec
    x = spec.x
    pitch = width + 2 * M * dx + 2 * dx
    plate = np.floor((x[:, 0] + M * dx) / pitch).astype(int)
    own = [plate == k for k in range(nk)]
    # the bonds that cross the crack line y = height / 2, their crossing point along x
    fam = spec.family
    bi, bj = fam.rows(), fam.col
    yi, yj = x[bi, 1] - height / 2, x[bj, 1] - height / 2
    cross = yi * yj < 0
    xc = x[bi, 0] + (x[bj, 0] - x[bi, 0]) * (-yi) / np.where(cross, yj - yi, 1.0)
    cross_k = [np.flatnonzero(cross & (plate[bi] == k)) for k in range(nk)]
    x0 = np.array([k * pitch for k in range(nk)])
    a_arr = np.array(a_list)
    own_b = [plate[bi] == k for k in range(nk)]

    def tips(state):
        out = []
        for k in range(nk):
            c = cross_k[k]
            intact = state[c]
            out.append(float(xc[c][intact].min() - x0[k]) if intact.any() else width)
        return np.array(out)

    steps = 0

    def relax():
        nonlocal steps
        fn = math.sqrt(float((spec.bamp**2).sum()))
        start = steps
        while True:
            sv.adr_step(chunk)
            steps += chunk
            if sv.residual()["free"] / fn < res_tol or steps - start >= max_relax:
                return steps - start < max_relax

    def set_loads(lam_new, lam_old):
        for k in range(nk):
            if lam_new[k] != lam_old[k]:
                spec.bamp[own[k]] *= 0.0 if lam_old[k] == 0 else lam_new[k] / lam_old[k]
        sv.loads.upload(spec)

    # 1. onset by linear extrapolation, then every plate scaled to its own onset
    sv.adr_step(200)  # past the traction ramp (100 fictitious steps)
    steps += 200
    ok = relax()
    R = sv.bond_energy_ratio()
    r_max = np.array([R[own[k]].max() for k in range(nk)])
    lam_on = lam_ref / np.sqrt(r_max)
    u = sv.displacements()
    for k in range(nk):
        u[own[k]] *= lam_on[k] / lam_ref
    sv.set_displacement(u)
    set_loads(lam_on, np.full(nk, lam_ref))
    sv.adr.reset()
    lam = lam_on.copy()
    tip0 = tips(sv.bond_state())
    active = np.ones(nk, bool)
    lam_growth = np.full(nk, math.nan)
    history = [[] for _ in range(nk)]
    converged = ok
    levels = cycles_total = 0
    relax_steps = []
    inc = coarse if coarse and coarse > step else step
    while active.any() and levels < max_levels:
        levels += 1
        if inc != step:
            saved = (sv.get_state(), spec.bamp.copy(), lam.copy(), [list(h) for h in history], steps)
        new = lam.copy()
        new[active] += inc
        set_loads(new, lam)
        lam = new
        was, lam_level = active.copy(), lam.copy()
        broken_level = np.zeros(nk, int)
        for _ in range(max_cycles):
            s0 = steps
            converged &= relax()
            relax_steps.append(steps - s0)
            st = sv.bond_state()
            before = np.array([st[ob].sum() for ob in own_b])
            nb = break_bonds(sim)
            cycles_total += 1
            st = sv.bond_state()
            after = np.array([st[ob].sum() for ob in own_b])
            broken_level += before - after
            tip = tips(st)
            done = active & (tip >= a_arr + growth * delta)
            if done.any() and inc != step:
                break
            if done.any():
                lam_growth[done] = lam[done]
                active &= ~done
                new = lam.copy()
                new[done] = 0.0
                set_loads(new, lam)
                lam = new
            if nb == 0 or not active.any():
                break
        if log:
            log(
                f"level {levels}: lam {np.round(lam_level, 3)}, "
                f"grown {np.round((tips(sv.bond_state()) - a_arr) / delta, 2)} delta, "
                f"relax steps {relax_steps[-8:]}"
            )
        if inc != step and done.any():  # back to the level before, on in fine steps
            state, bamp, lam, history, _ = saved
            sv.set_state(state)
            spec.bamp[...] = bamp
            sv.loads.upload(spec)
            inc = step
            continue
        tip = tips(sv.bond_state())
        for k in np.flatnonzero(was):
            history[k].append(
                {
                    "lam": float(lam_level[k]),
                    "growth": float((tip[k] - a_list[k]) / delta),
                    "broken": int(broken_level[k]),
                }
            )
    rows = []
    for k, f in enumerate(offsets):
        rows.append(
            {
                "f": f,
                "a": a_list[k],
                "sigma_lefm": float(s_lefm[k]),
                "onset_ratio": float(lam_on[k]),
                "ratio": float(lam_growth[k]),
                "tip0": float(tip0[k] - a_list[k]) / dx,
                "history": history[k],
            }
        )
    ratios = np.array([r["ratio"] for r in rows])
    onset = np.array([r["onset_ratio"] for r in rows])
    # ok: every plate reached its growth; ``converged`` False where some relax reached
    # max_relax (seen only in the cycles of a running crack, after its level was decided)
    ok = bool(np.isfinite(ratios).all())
    return {
        "kind": kind,
        "dx": dx,
        "width": width,
        "height": height,
        "a_over_w": a_over_w,
        "delta": delta,
        "growth": growth,
        "step": step,
        "res_tol": res_tol,
        "n": int(len(x)),
        "rows": rows,
        "levels": levels,
        "coarse": coarse,
        "relax_steps": relax_steps,
        "cycles": cycles_total,
        "adr_steps": steps,
        "converged": converged,
        "capped_relaxes": int(sum(n >= max_relax for n in relax_steps)),
        "status": "ok" if ok else ("no growth" if converged else "not converged"),
        "mean_ratio": float(ratios.mean()),
        "spread": float(ratios.max() - ratios.min()),
        "min_ratio": float(ratios.min()),
        "max_ratio": float(ratios.max()),
        "onset_mean": float(onset.mean()),
        "onset_spread": float(onset.max() - onset.min()),
        "wall_s": time.time() - t_wall,
    }


# ----------------------------------------------------------------------------- 3. dynamic propagation


def strip_scene(kind: str, *, dx: float, height: float, length: float, a0: float, safety: float = 0.8) -> dict:
    """Strip x in [0, length], y in [0, height] [m], crack from the left edge to (a0, height/2)
    between particle rows; grips: the two rows at the top and bottom edges, fixed (both
    components) and unbreakable."""
    grips = [{"type": "rectangle", "y": [height - 2 * dx, None]}, {"type": "rectangle", "y": [None, 2 * dx]}]
    return {
        "name": f"strip_{kind}",
        "geometry": {
            "shapes": [{"type": "rectangle", "x": [0.0, length], "y": [0.0, height]}],
            "cracks": [{"from": [-dx, height / 2], "to": [a0, height / 2]}],
        },
        "lattice": {"type": "square", "dx": dx},
        "horizon": {"m": M},
        "material": material(kind),
        "boundary": [
            {"type": "fixed", "region": grips[0]},
            {"type": "fixed", "region": grips[1]},
            {"type": "no_fail", "region": grips[0]},
            {"type": "no_fail", "region": grips[1]},
        ],
        "time": {"t_end": 1.0, "safety": safety},
    }


def crack_tip(x: np.ndarray, cracked: np.ndarray, *, y_axis: float, band: float, start: float, gap: float) -> float:
    """x [m] of the crack tip along a straight crack on the line y = y_axis: the largest x
    of the cracked particles within ``band`` of the axis that are connected to ``start``
    (the pre-crack tip) by cracked particles no more than ``gap`` apart along x. Isolated
    damage ahead of the crack (a wave reflected from a grip, a far-off defect) does not
    move the tip; a branch that leaves the band stops it (reported as a stall)."""
    sel = cracked & (np.abs(x[:, 1] - y_axis) < band) & (x[:, 0] > start - gap)
    tip = start
    for xv in np.sort(x[sel, 0]):
        if xv - tip > gap:
            break
        tip = max(tip, xv)
    return tip


def dynamic_propagation(
    kind: str,
    *,
    dx: float = 1e-3,
    height: float = 0.04,
    length: float = 0.4,
    load: float = 2.0,
    safety: float = 0.8,
    sample_every: int = 10,
) -> dict:
    """A crack in a pre-stretched strip under fixed grips.

    Set-up: the grips are displaced apart to a uniform strain eps_yy between them (eps_xx = 0)
    chosen so that the stored energy per unit length, G_avail = 1/2 C11 eps^2 (height - 4 dx),
    is ``load`` x G_c; ADR (no failure) relaxes that field around the pre-crack (length
    1.5 height) to equilibrium; then explicit dynamics from rest with the grips fixed.
    G_avail is measured on the relaxed PD field (strain energy of a column midway between the
    tip and the far end, per unit length). The tip (:func:`crack_tip`) is sampled every
    ``sample_every`` steps: cracked = damage increase above 0.8 x the damage of the
    pre-crack's face particles (the smallest damage a straight crack between two rows gives
    its faces on this lattice); band and gap 2 delta.

    Measured: the steady speed (least-squares slope of tip(t) over the tips between
    a0 + height and length - height), the same slope over the two halves of that window
    (steadiness), the dissipated energy per unit crack area over that window, Gamma. Compared
    with (a) Freund's equation of motion G(v) = G_avail (1 - v / c_R) = G_c, i.e.
    v_F = c_R (1 - G_c / G_avail), and with the measured Gamma instead of G_c; (b) the energy
    flux of a steady crack in a strip, Gamma + (wake energy per unit length) = G_avail."""
    t_wall = time.time()
    el = elastic(kind)
    g = 2 * dx
    h_el = height - 2 * g
    eps = math.sqrt(2 * load * G_C / (el["C11"] * h_el))
    a0 = 1.5 * height + 0.3 * dx
    scene = strip_scene(kind, dx=dx, height=height, length=length, a0=a0, safety=safety)
    adr = _adr(scene)
    x = adr.spec.x
    u0 = np.zeros_like(x)
    u0[:, 1] = eps * (np.clip(x[:, 1], g, height - g) - height / 2)
    adr.solver.set_displacement(u0)
    n_adr = 0
    while True:
        adr.solver.adr_step(200)
        n_adr += 200
        res = adr.solver.residual()["relative"]
        if res < 1e-5 or n_adr >= 20000:
            break
    u = adr.displacements()
    w = adr.strain_energy_density()
    xc = 0.5 * (a0 + length)
    col = np.abs(x[:, 0] - xc) < 0.5 * dx
    g_avail = float(w[col].sum() * dx)  # sum W dA / dx per unit thickness = J/m^2
    sim = _explicit(scene)
    sim.solver.set_displacement(u)
    sim.solver.compute_forces()  # accelerations of the pre-stretched state for the first half kick
    e0 = sim.energies()
    d0 = sim.damage()
    face = (np.abs(np.abs(x[:, 1] - height / 2) - 0.5 * dx) < 0.1 * dx) & (x[:, 0] > M * dx) & (x[:, 0] < a0 - M * dx)
    thr = 0.8 * float(np.median(d0[face]))
    delta = M * dx
    ts, tips, diss = [], [], []
    status = "ok"
    t_max = 3.0 * (length - a0) / (0.2 * el["c_R"]) if load > 1.05 else 3.0 * (length - a0) / (0.05 * el["c_R"])
    while sim.t < t_max:
        sim.step(sample_every)
        e = sim.energies()
        if not _finite(e) or e["strain"] + e["kinetic"] > 10 * e0["strain"]:
            status = "diverged"
            break
        cracked = sim.damage() - d0 > thr
        tip = crack_tip(x, cracked, y_axis=height / 2, band=2 * delta, start=a0, gap=2 * delta)
        ts.append(sim.t)
        tips.append(tip)
        diss.append(e["dissipated"])
        if tip > length - 0.5 * height:
            break
    ts, tips, diss = np.array(ts), np.array(tips), np.array(diss)
    e = sim.energies()
    out = {
        "kind": kind,
        "dx": dx,
        "height": height,
        "length": length,
        "load": load,
        "safety": safety,
        "dt": sim.dt,
        "n": int(len(x)),
        "eps": eps,
        "g_avail": g_avail,
        "g_avail_continuum": 0.5 * el["C11"] * eps**2 * h_el,
        "c_R": el["c_R"],
        "adr_steps": n_adr,
        "adr_residual": res,
        "threshold": thr,
        "status": status,
        "steps": sim.solver.n_steps,
        "history": {"t": ts.tolist(), "tip": tips.tolist(), "dissipated": diss.tolist()},
        "balance": (e0["strain"] - e["strain"] - e["kinetic"] - e["dissipated"]) / e0["strain"],
    }
    lo, hi = a0 + height, length - height
    sel = (tips >= lo) & (tips <= hi)
    if status == "ok" and tips.size and tips[-1] < hi:
        status = "stalled" if tips.max() > a0 + delta else "no growth"
        out["status"] = status
    if status == "ok" and sel.sum() >= 6:
        tt, xx, dd = ts[sel], tips[sel], diss[sel]
        v = float(np.polyfit(tt, xx, 1)[0])
        k = len(tt) // 2
        v1 = float(np.polyfit(tt[:k], xx[:k], 1)[0])
        v2 = float(np.polyfit(tt[k:], xx[k:], 1)[0])
        gamma = float(np.polyfit(xx, dd, 1)[0]) / THICK  # dD/da per thickness [J/m^2]
        v_f = el["c_R"] * (1 - G_C / g_avail)
        v_fg = el["c_R"] * (1 - gamma / g_avail)
        out.update(
            speed=v,
            speed_first_half=v1,
            speed_second_half=v2,
            speed_over_cR=v / el["c_R"],
            v_freund=v_f,
            ratio_freund=v / v_f if v_f > 0 else float("nan"),
            gamma=gamma,
            gamma_over_Gc=gamma / G_C,
            v_freund_gamma=v_fg,
            ratio_freund_gamma=v / v_fg if v_fg > 0 else float("nan"),
            flux_ratio=gamma / g_avail,
        )
    out["wall_s"] = time.time() - t_wall
    return out


# ----------------------------------------------------------------------------- 4. energy conservation


def plate_scene(kind: str, *, dx: float = 1e-3, lx: float = 0.04, ly: float = 0.02, safety: float = 0.8) -> dict:
    """Free plate [0, lx] x [0, ly] [m], no loads."""
    return {
        "name": f"plate_{kind}",
        "geometry": {"shapes": [{"type": "rectangle", "x": [0.0, lx], "y": [0.0, ly]}]},
        "lattice": {"type": "square", "dx": dx},
        "horizon": {"m": M},
        "material": material(kind),
        "time": {"t_end": 1.0, "safety": safety},
    }


def energy_conservation(
    kind: str,
    *,
    steps: int = 10000,
    sample_every: int = 10,
    v0: float = 0.5,
    width: float = 8e-3,
    safety: float = 0.8,
    **kw,
) -> dict:
    """Energy K + U of an undamaged free plate after a pulse: a smooth velocity pulse
    v_x = v0 exp(-((x - x0) / width)^2), x0 = lx / 4 (v0 = 0.5 m/s: strains about v0 / c_p =
    1.5e-4, a tenth of the failure strain; broken bonds are counted), which splits into two
    waves that cross the plate and reflect at its free edges about 200 times in 10^4 steps.
    Velocity Verlet conserves a shadow energy; K + U oscillates about it by O((omega dt)^2)
    (measured: the maximum falls 4.0x from safety 0.8 to 0.4 and 3.9x from a 4 mm to an
    8 mm pulse), so a traction switched on abruptly, which excites the highest lattice
    modes, shows that oscillation rather than the integration. Drift figure:
    max |E(t) - E(0)| / E(0) over ``steps`` steps, sampled every ``sample_every``; trend: the
    change of a least-squares line through E(t) over the run (a secular drift, where the
    maximum also holds the bounded oscillation)."""
    t_wall = time.time()
    sim = _explicit(plate_scene(kind, safety=safety, **kw))
    x = sim.spec.x
    x0 = float(x[:, 0].min() + 0.25 * np.ptp(x[:, 0]))
    v = np.zeros_like(x)
    v[:, 0] = v0 * np.exp(-(((x[:, 0] - x0) / width) ** 2))
    sim.solver.set_velocity(v)
    e0 = sim.energies()
    e_p = e0["kinetic"] + e0["strain"]
    steps_l, dev = [0], [0.0]
    status = "ok"
    while sim.solver.n_steps < steps:
        sim.step(min(sample_every, steps - sim.solver.n_steps))
        e = sim.energies()
        tot = e["kinetic"] + e["strain"] - e["external_work"]
        if not math.isfinite(tot):
            status = "diverged"
            break
        steps_l.append(sim.solver.n_steps)
        dev.append(tot / e_p - 1)
    dev_a = np.array(dev)
    st = np.array(steps_l)
    trend = np.polyfit(st, dev_a, 1)[0] * st[-1] if len(st) > 2 else float("nan")
    return {
        "kind": kind,
        "n": sim.spec.n,
        "safety": safety,
        "dt": sim.dt,
        "steps": int(st[-1]),
        "status": status,
        "E0": e_p,
        "max_drift": float(np.abs(dev_a).max()),
        "trend": float(trend),
        "broken_bonds": sim.energies()["broken_bonds"],
        "history": {"step": st.tolist(), "dev": dev_a.tolist()},
        "wall_s": time.time() - t_wall,
    }


# ----------------------------------------------------------------------------- report


# Each entry: the runs of a check, (width [m], safety) for the separation, (dx [m], quadratic
# check) for LEFM, (load, safety) for the strip; the quick set is what the tests assert.
def bar_on_wall(*, dx: float, length: float, height: float, speed: float = 5.0) -> dict:
    """A bar (plane strain, nu = 0.25, E = 70 GPa, rho = 2700 kg/m^3; all v_y held at 0: uniaxial
    strain) hits a fixed rigid wall (a prescribed impactor with velocity 0) at ``speed`` [m/s]:
    the contact time against 2 L / c with c = sqrt((lambda + 2 mu)/rho), the coefficient of
    restitution (-mean v_x after / before) and the energy balance."""
    E, nu, rho = 70e9, 0.25, 2700.0
    scene = {
        "name": "bar_on_wall",
        "geometry": {"shapes": [{"type": "rectangle", "x": [0.0, length], "y": [0.0, height]}]},
        "lattice": {"dx": dx},
        "horizon": {"m": M},
        "material": {"E": E, "nu": nu, "rho": rho, "G_c": 1e9, "plane": "strain", "thickness": dx},
        "initial": [{"type": "velocity", "region": {"type": "all"}, "value": [speed, 0.0]}],
        "boundary": [{"type": "velocity", "region": {"type": "all"}, "components": ["y"], "value": 0.0}],
        "impactors": [
            {
                "type": "rectangle",
                "name": "wall",
                "center": [length - 0.03 * dx + 0.25 * length, height / 2],
                "size": [0.5 * length, 4 * height],
                "velocity_history": [[0.0, 0.0, 0.0]],
            }
        ],
        "time": {"t_end": 1.0},
    }
    from cbpd_taichi import schema
    from cbpd_taichi.simulation import Simulation

    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    c = math.sqrt((lam + E / (1 + nu)) / rho)
    t0 = time.time()
    sim = Simulation.from_scene(schema.validate(scene))
    sim.run(2.2 * length / c + 40 * sim.dt)
    s = sim.solver
    imp = s.terms[-1].summary()["impactors"][0]
    T = imp["contact_end"] - imp["contact_start"] + s.dt
    e = s.energies()
    held = e["kinetic"] + e["strain"] + e["dissipated"] + e["contact"] + e["friction"] + e["impactor_kinetic"]
    return {
        "dx": dx,
        "length": length,
        "L_over_dx": length / dx,
        "n": s.n,
        "contact_time": T,
        "two_L_over_c": 2 * length / c,
        "ratio": T / (2 * length / c),
        "restitution": -float(s.velocities()[:, 0].mean()) / speed,
        "balance": abs(held - e["external_work"]) / e["external_work"],
        "wall_s": time.time() - t0,
    }


def disc_collision(*, dx: float = 1e-3, speed: float = 50.0) -> dict:
    """Two glass discs (radius 10 mm, 3.5 mm apart: beyond the horizon, so unbonded) fly at each
    other at +-``speed`` [m/s] with contact only: momentum, energy balance and the closest
    approach over the collision, sampled every 2 us for 80 us."""
    from cbpd_taichi import schema
    from cbpd_taichi.simulation import Simulation

    c2 = 0.0235
    reg = lambda cx: {"type": "circle", "center": [cx, 0.0], "radius": 0.0101}  # noqa: E731
    scene = {
        "name": "two_discs",
        "geometry": {
            "shapes": [
                {"type": "circle", "center": [0.0, 0.0], "radius": 0.01},
                {"type": "circle", "center": [c2, 0.0], "radius": 0.01},
            ]
        },
        "lattice": {"dx": dx},
        "horizon": {"m": M},
        "material": {"E": 72e9, "nu": 0.22, "rho": 2440.0, "G_c": 1e6, "plane": "stress", "thickness": dx},
        "initial": [
            {"type": "velocity", "region": reg(0.0), "value": [speed, 0.0]},
            {"type": "velocity", "region": reg(c2), "value": [-speed, 0.0]},
        ],
        "contact": {},
        "time": {"t_end": 80e-6},
    }
    t0 = time.time()
    sim = Simulation.from_scene(schema.validate(scene))
    s = sim.solver

    def mom():
        return (s.velocities() * s.spec.vol[:, None]).sum(axis=0) * s.rho

    p0 = mom()
    scale = s.rho * s.spec.vol.sum() * speed
    worst_p, worst_e, closest = 0.0, 0.0, math.inf
    for k in range(40):
        sim.run((k + 1) * 2e-6)
        e = s.energies()
        held = e["kinetic"] + e["strain"] + e["dissipated"] + e["contact"] + e["friction"] + e["impactor_kinetic"]
        worst_e = max(worst_e, abs(held - e["external_work"]) / e["external_work"])
        worst_p = max(worst_p, float(np.abs(mom() - p0).max()) / scale)
        closest = min(closest, s.terms[0].measures()["closest"])
    v = s.velocities()
    left = s.spec.x[:, 0] < c2 / 2
    return {
        "speed": speed,
        "n": s.n,
        "momentum": worst_p,
        "balance": worst_e,
        "closest": closest,
        "rebound": float(-v[left, 0].mean() / speed),
        "wall_s": time.time() - t0,
    }


FULL = {
    "separation": {"dx": 1e-3, "front_speed": 100.0, "runs": ((0.12, 0.8), (0.06, 0.8), (0.12, 0.2))},
    "lefm": {"width": 0.06, "runs": ((2e-3, True), (1e-3, False))},
    "dynamic": {
        "dx": 1e-3,
        "height": 0.04,
        "length": 0.4,
        "runs": ((1.4, 0.8), (2.0, 0.8)),
        "fine": ("cbpd_nu0.2", 0.2),
    },
    "energy": {"steps": 10000, "safeties": (0.8, 0.4)},
    "contact": {"bars": ((1e-3, 0.04), (1e-3, 0.08), (5e-4, 0.08), (2.5e-4, 0.08)), "height": 0.02},
}
QUICK = {
    "separation": {"dx": 1e-3, "front_speed": 100.0, "runs": ((0.12, 0.8),)},
    "lefm": {"width": 0.06, "runs": ((2e-3, True),)},
    "dynamic": {"dx": 1e-3, "height": 0.02, "length": 0.15, "runs": ((2.0, 0.8),), "fine": None},
    "energy": {"steps": 10000, "safeties": (0.8,)},
    "contact": {"bars": ((1e-3, 0.04),), "height": 0.02},
}
BANDS = {
    "separation": 0.05,
    "lefm": 0.15,
    "freund": 0.20,
    "energy": 0.01,
    "energy_trend": 0.001,
    "steady": 0.10,
    "flux": 0.02,
}


def run_all(cfg: dict, only=None, log=print) -> dict:
    res = {}
    want = only or ("separation", "lefm", "dynamic", "energy", "contact")
    if "separation" in want:
        c = cfg["separation"]
        res["separation"] = []
        for kind in KINDS:
            for width, sf in c["runs"]:
                r = separation(kind, dx=c["dx"], width=width, front_speed=c["front_speed"], safety=sf)
                log(
                    f"separation {kind:11s} W {width * 1e3:g} mm safety {sf}: D/(G_c h W) = {r['ratio']:.4f} "
                    f"({r['status']}), {r['wall_s']:.1f} s"
                )
                res["separation"].append(r)
        res["bond_release"] = []
        for kind in KINDS:
            r = bond_release(kind)
            log(
                f"bond release {kind:11s}: released / criterion {r['critical']:.4f} (first to break), "
                f"{r['family']:.4f} (family)"
            )
            res["bond_release"].append(r)
    if "lefm" in want:
        c = cfg["lefm"]
        res["lefm"] = []
        for kind in KINDS:
            for dx, quad in c["runs"]:
                r = lefm_initiation(kind, dx=dx, width=c["width"], check_quadratic=quad)
                log(
                    f"lefm {kind:11s} dx {dx * 1e3:g} mm: sigma_init/sigma_LEFM = {r['mean_ratio']:.4f} "
                    f"[{r['min_ratio']:.3f}, {r['max_ratio']:.3f}], {r['wall_s']:.1f} s"
                )
                res["lefm"].append(r)
    if "dynamic" in want:
        c = cfg["dynamic"]
        res["dynamic"] = []
        for kind in KINDS:
            runs = list(c["runs"])
            if c["fine"] and c["fine"][0] == kind:
                runs += [(load, c["fine"][1]) for load, _ in c["runs"]]
            for load, sf in runs:
                r = dynamic_propagation(kind, dx=c["dx"], height=c["height"], length=c["length"], load=load, safety=sf)
                log(
                    f"dynamic {kind:11s} G/G_c {r['g_avail'] / G_C:.2f} safety {sf}: v = "
                    f"{r.get('speed', float('nan')):.0f} m/s, v/v_F = {r.get('ratio_freund', float('nan')):.3f} "
                    f"({r['status']}), {r['wall_s']:.1f} s"
                )
                res["dynamic"].append(r)
    if "energy" in want:
        c = cfg["energy"]
        res["energy"] = []
        for kind in KINDS:
            for sf in c["safeties"]:
                r = energy_conservation(kind, steps=c["steps"], safety=sf)
                log(
                    f"energy {kind:11s} safety {sf}: max drift {r['max_drift']:.2e}, trend {r['trend']:.2e}, "
                    f"{r['wall_s']:.1f} s"
                )
                res["energy"].append(r)
    if "contact" in want:
        c = cfg["contact"]
        res["contact_bar"] = []
        for dx, length in c["bars"]:
            r = bar_on_wall(dx=dx, length=length, height=c["height"])
            log(
                f"contact bar L/dx {r['L_over_dx']:g}: contact time / (2L/c) = {r['ratio']:.4f}, restitution "
                f"{r['restitution']:.4f}, balance {r['balance']:.2e}, {r['wall_s']:.1f} s"
            )
            res["contact_bar"].append(r)
        r = disc_collision()
        log(f"contact discs: momentum {r['momentum']:.1e}, balance {r['balance']:.2e}, closest {r['closest']:.3f} d_c")
        res["contact_discs"] = [r]
    return res


def passes(check: str, r: dict) -> bool:
    """Whether one run of a check is inside its band (the bands the tests assert)."""
    if r.get("status", "ok") != "ok":
        return False
    if check == "separation":
        return r["broken_crossing"] == r["n_crossing"] and abs(r["ratio"] - 1) <= BANDS["separation"]
    if check == "lefm":
        return (
            r["converged"]
            and abs(r["mean_ratio"] - 1) <= BANDS["lefm"]
            and all(row["global_max_at_tip"] for row in r["rows"])
        )
    if check == "dynamic":
        return (
            "speed" in r
            and abs(r["speed_first_half"] / r["speed_second_half"] - 1) <= BANDS["steady"]
            and r["speed"] < r["c_R"]
            and r["flux_ratio"] <= 1 + BANDS["flux"]
            and abs(r["ratio_freund"] - 1) <= BANDS["freund"]
        )
    if check == "energy":
        return r["broken_bonds"] == 0 and abs(r["trend"]) <= BANDS["energy_trend"] and r["max_drift"] <= BANDS["energy"]
    raise ValueError(check)


def _fmt(v, p=3):
    if v is None:
        return "–"
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return f"{v:,}"
    if not math.isfinite(v):
        return "–"
    return f"{v:.{p}f}"


def _verdict(ok: bool) -> str:
    return "pass" if ok else "**fail**"


def figures(res: dict, out: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = {}
    colors = {"cbpd_nu0.2": "C0", "cbpd_nu0.3": "C1", "bond_based": "C2"}
    if res.get("separation"):
        fig, ax = plt.subplots(figsize=(6.4, 3.8))
        for r in res["separation"]:
            h = r["history"]
            ls = "-" if r["safety"] == 0.8 else "--"
            ax.plot(
                np.array(h["t"]) * 1e6,
                h["dissipated"],
                ls,
                color=colors[r["kind"]],
                label=f"{LABEL[r['kind']]}, safety {r['safety']}",
            )
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhspan(1 - BANDS["separation"], 1 + BANDS["separation"], color="0.9")
        ax.set_xlabel("t [us]")
        ax.set_ylabel("dissipated / (G_c h W)")
        ax.legend(fontsize=7)
        ax.set_title("Separation of a bar across one plane")
        fig.tight_layout()
        fig.savefig(out / "separation.png", dpi=120)
        plt.close(fig)
        names["separation"] = "separation.png"
    if res.get("lefm"):
        fig, ax = plt.subplots(figsize=(6.4, 3.8))
        for r in res["lefm"]:
            ff = [row["f"] for row in r["rows"]]
            rr = [row["ratio"] for row in r["rows"]]
            ax.plot(
                ff,
                rr,
                "o-" if r["dx"] == min(q["dx"] for q in res["lefm"]) else "s--",
                color=colors[r["kind"]],
                label=f"{LABEL[r['kind']]}, dx = {r['dx'] * 1e3:g} mm (mean {r['mean_ratio']:.3f})",
            )
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhspan(1 - BANDS["lefm"], 1 + BANDS["lefm"], color="0.9")
        ax.set_xlabel("tip position within a lattice cell, (a mod dx) / dx")
        ax.set_ylabel("sigma_init / sigma_LEFM")
        ax.legend(fontsize=7)
        ax.set_title("Edge-cracked plate: initiation load against K_I = K_Ic")
        fig.tight_layout()
        fig.savefig(out / "lefm.png", dpi=120)
        plt.close(fig)
        names["lefm"] = "lefm.png"
    if res.get("dynamic"):
        fig, ax = plt.subplots(figsize=(6.4, 3.8))
        for r in res["dynamic"]:
            h = r["history"]
            ls = "-" if r["safety"] == 0.8 else ":"
            ax.plot(
                np.array(h["t"]) * 1e6,
                np.array(h["tip"]) * 1e3,
                ls,
                color=colors[r["kind"]],
                lw=1,
                label=f"{LABEL[r['kind']]}, G/G_c {r['g_avail'] / G_C:.2f}, safety {r['safety']}",
            )
        ax.set_xlabel("t [us]")
        ax.set_ylabel("crack tip x [mm]")
        ax.legend(fontsize=6)
        ax.set_title("Crack in a pre-stretched strip (fixed grips)")
        fig.tight_layout()
        fig.savefig(out / "dynamic.png", dpi=120)
        plt.close(fig)
        names["dynamic"] = "dynamic.png"
    if res.get("energy"):
        fig, ax = plt.subplots(figsize=(6.4, 3.4))
        for r in res["energy"]:
            h = r["history"]
            ax.plot(
                np.array(h["step"]) * r["dt"] * 1e6,
                np.array(h["dev"]) * 100,
                "-" if r["safety"] == 0.8 else ":",
                color=colors[r["kind"]],
                lw=0.6,
                label=f"{LABEL[r['kind']]}, safety {r['safety']}",
            )
        ax.set_xlabel("t [us] (10^4 steps)")
        ax.set_ylabel("(E - E(0)) / E(0) [%]")
        ax.legend(fontsize=7)
        ax.set_title("Undamaged plate after a pulse: total energy")
        fig.tight_layout()
        fig.savefig(out / "energy.png", dpi=120)
        plt.close(fig)
        names["energy"] = "energy.png"
    return names


def _pick(rs, **kw):
    return next((r for r in rs or () if all(r.get(k) == v for k, v in kw.items())), None)


def _summary_rows(res: dict) -> list[str]:
    """One line per check: the headline figure of each material and its verdict."""
    L = ["| check | band | " + " | ".join(LABEL[k] for k in KINDS) + " |", "|---|---|" + "---|" * len(KINDS)]
    if res.get("separation"):
        cells = []
        for k in KINDS:
            rs = [r for r in res["separation"] if r["kind"] == k and r["safety"] == 0.8]
            r = max(rs, key=lambda q: q["width"]) if rs else None
            cells.append("–" if r is None else f"{_fmt(r['ratio'], 3)} ({_verdict(passes('separation', r))})")
        L.append(
            f"| 1. separation: D / (G_c h W), W = {max(r['width'] for r in res['separation']) * 1e3:g} mm | "
            f"+-{BANDS['separation']:.0%} | " + " | ".join(cells) + " |"
        )
    if res.get("lefm"):
        cells = []
        for k in KINDS:
            rs = sorted((r for r in res["lefm"] if r["kind"] == k), key=lambda r: -r["dx"])
            if not rs:
                cells.append("–")
                continue
            ok = all(passes("lefm", r) for r in rs) and (
                len(rs) < 2 or abs(rs[-1]["mean_ratio"] - 1) < abs(rs[0]["mean_ratio"] - 1)
            )
            cells.append(" -> ".join(_fmt(r["mean_ratio"], 3) for r in rs) + f" ({_verdict(ok)})")
        dxs = sorted({r["dx"] for r in res["lefm"]}, reverse=True)
        L.append(
            f"| 2. LEFM: sigma_init / sigma_LEFM, dx = {' -> '.join(f'{d * 1e3:g}' for d in dxs)} mm | "
            f"+-{BANDS['lefm']:.0%}, finer closer | " + " | ".join(cells) + " |"
        )
    if res.get("dynamic"):
        cells = []
        for k in KINDS:
            rs = [r for r in res["dynamic"] if r["kind"] == k and r["safety"] == 0.8]
            cells.append(
                ", ".join(f"{_fmt(r.get('ratio_freund'), 2)} ({_verdict(passes('dynamic', r))})" for r in rs) or "–"
            )
        loads = sorted({round(r["load"], 2) for r in res["dynamic"]})
        L.append(
            f"| 3. strip: v / v_Freund at G_avail / G_c about {', '.join(f'{q:g}' for q in loads)} | "
            f"+-{BANDS['freund']:.0%} (aim); steady, < c_R, flux <= 1 | " + " | ".join(cells) + " |"
        )
    if res.get("energy"):
        cells = []
        for k in KINDS:
            r = _pick(res["energy"], kind=k, safety=0.8)
            cells.append("–" if r is None else f"{r['max_drift']:.2%} ({_verdict(passes('energy', r))})")
        L.append(
            f"| 4. energy: max drift over 10^4 steps | {BANDS['energy']:.0%}, trend {BANDS['energy_trend']:.1%} | "
            + " | ".join(cells)
            + " |"
        )
    return L


def _separation_findings(res: dict) -> list[str]:
    rs = res.get("separation") or []
    out = []
    a = _pick(rs, kind="cbpd_nu0.2", safety=0.8, width=0.12) or _pick(rs, kind="cbpd_nu0.2", safety=0.8)
    a2 = _pick(rs, kind="cbpd_nu0.2", safety=0.2)
    if a:
        t = (
            f"**CBPD, nu = 0.2** dissipates {_fmt(a['ratio'], 3)} G_c h W. The bar separates across the plane "
            f"alone ({a['broken_other']} other bonds broken) and the lattice crossing sum is "
            f"{_fmt(a['crossing_sum_ratio'], 3)}, and the broken bonds release on average "
            f"{_fmt(a['released_over_criterion'], 3)} times their criterion energy"
        )
        if a2:
            t += f", {_fmt(a2['released_over_criterion'], 3)} at safety 0.2, so not a time-step effect"
        br = _pick(res.get("bond_release"), kind="cbpd_nu0.2")
        if br:
            t += (
                f"; single bonds under homogeneous stress release {br['family']:.3f} times their criterion energy "
                f"over the family, {br['critical']:.3f} for the first to break"
            )
        t += (
            ". The criterion is the energy a bond's removal releases (material.bond_energy: released): removing "
            "bond ij from particle i's family lowers S0 S2 - S1^2 by exactly w_ij Q_i, so a break releases the "
            "stretch energy plus 1/2 k_t (Q_i + Q_j) V_i V_j beta. With the paper's Eq. 39 averaged over both "
            "ends (bond_energy: eq39, which counts half of the pair terms) this bar dissipated 1.052 G_c h W and "
            "a bond that only rotates released twice its criterion energy (measured before the change)."
        )
        out.append(t)
    b = _pick(rs, kind="cbpd_nu0.3", safety=0.8, width=0.12)
    b6 = _pick(rs, kind="cbpd_nu0.3", safety=0.8, width=0.06)
    if b or b6:
        q = b or b6
        br = _pick(res.get("bond_release"), kind="cbpd_nu0.3")
        t = (
            f"**CBPD, nu = 0.3** (k_t < 0, the stretch form of the pair term): released / criterion "
            f"{_fmt(q['released_over_criterion'], 3)}"
            + (f" (single bonds: {br['family']:.3f} over the family)" if br else "")
            + "; "
            f"{q['broken_other']} bonds off the plane break (short bonds parallel to the pull beside the "
            f"plane), which add {_fmt(q['other_criterion_ratio'], 3)} G_c h W"
        )
        if b and b6:
            t += (
                f"; D / (G_c h W) = {_fmt(b['ratio'], 3)} at W = 120 mm and {_fmt(b6['ratio'], 3)} at 60 mm "
                f"({b6['broken_other']} off-plane bonds): the off-plane bonds make the difference."
            )
        else:
            t += "."
        out.append(t)
    c = _pick(rs, kind="bond_based", safety=0.8, width=0.12) or _pick(rs, kind="bond_based", safety=0.8)
    c2 = _pick(rs, kind="bond_based", safety=0.2)
    if c:
        t = (
            f"**Bond-based**: {_fmt(c['ratio'], 3)} G_c h W: released / criterion "
            f"{_fmt(c['released_over_criterion'], 3)} (a single bond releases exactly its criterion energy, as "
            f"it should), {c['broken_other']} bonds off the plane ({_fmt(c['other_criterion_ratio'], 3)} G_c h W, "
            f"near the free edges where the front enters and leaves), energy balance "
            f"{_fmt(100 * c['balance'], 2)} %"
        )
        if c2:
            t += (
                f"; at safety 0.2: {_fmt(c2['ratio'], 3)}, released / criterion "
                f"{_fmt(c2['released_over_criterion'], 3)}, balance {_fmt(100 * c2['balance'], 2)} %"
            )
        out.append(t + ".")
    return out


def _dynamic_findings(res: dict) -> list[str]:
    rs = res.get("dynamic") or []
    out = []
    ok = [r for r in rs if "ratio_freund" in r]
    if not ok:
        return out
    lo, hi = min(r["ratio_freund"] for r in ok), max(r["ratio_freund"] for r in ok)
    n_in = sum(abs(r["ratio_freund"] - 1) <= BANDS["freund"] for r in ok)
    out.append(
        f"v / v_F = {lo:.2f} to {hi:.2f} ({n_in} of {len(ok)} runs within the aim of "
        f"{BANDS['freund']:.0%}). The comparison does not fit this set-up: in a strip under fixed grips a crack "
        "longer than the strip is high runs in a steady state whose energy flux into the tip is the stored "
        "energy per unit length ahead of it, G_avail, at any speed (the J integral around the strip: "
        "W H far ahead, nothing far behind), whereas Freund's G(v) ~ G_static (1 - v/c_R) is the flux into "
        "a crack in an unbounded body before reflected waves return. The steady speed is where the model's "
        "own dissipation per unit area, Gamma(v), plus the energy left in the wake equals G_avail; the "
        "*flux* column shows that share going into broken bonds."
    )
    f = [r for r in ok if r["kind"] == "cbpd_nu0.2" and r["safety"] != 0.8]
    if f:
        parts = ", ".join(
            f"{r['gamma_over_Gc']:.2f} G_c at {r['speed_over_cR']:.2f} c_R" for r in sorted(f, key=lambda r: r["speed"])
        )
        out.append(
            f"Gamma rises with speed (CBPD, nu = 0.2, safety 0.2: {parts}): the dynamic fracture energy of the lattice."
        )
        for r in f:
            d = _pick(rs, kind="cbpd_nu0.2", safety=0.8, load=r["load"])
            if d and "speed" in d:
                out.append(
                    f"Time step, CBPD at G_avail / G_c = {r['g_avail'] / G_C:.2f}: {d['speed']:.0f} m/s at "
                    f"the default step (energy balance {100 * d['balance']:.2f} %) against {r['speed']:.0f} "
                    f"m/s at safety {r['safety']} ({100 * r['balance']:.2f} %)"
                    + (
                        ": the steady speed is not converged in the time step at the default step."
                        if abs(d["speed"] / r["speed"] - 1) > 0.05
                        else "."
                    )
                )
    bad = [r for r in ok if r["flux_ratio"] > 1 + BANDS["flux"] or abs(r["balance"]) > BANDS["flux"]]
    for r in bad:
        out.append(
            f"{LABEL[r['kind']]} at G_avail / G_c = {r['g_avail'] / G_C:.2f}, safety {r['safety']}: flux "
            f"{r['flux_ratio']:.2f}, energy balance {100 * r['balance']:.2f} %: "
            + (
                "more is dissipated than the strip supplies."
                if r["flux_ratio"] > 1 + BANDS["flux"]
                else "the energy balance leaves the run gate's 2 %."
            )
        )
    unsteady = [r for r in ok if abs(r["speed_first_half"] / r["speed_second_half"] - 1) > BANDS["steady"]]
    for r in unsteady:
        out.append(
            f"{LABEL[r['kind']]} at G_avail / G_c = {r['g_avail'] / G_C:.2f}, safety {r['safety']}: not "
            f"steady within {BANDS['steady']:.0%} ({r['speed_first_half']:.0f} then "
            f"{r['speed_second_half']:.0f} m/s over the two halves of the window)."
        )
    return out


def write_report(res: dict, out: Path, *, mode: str, wall: float) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    figs = figures(res, out)
    L = []
    w = L.append
    w("# Verification against fracture mechanics\n")
    w(
        f"Written by `python tools/verify.py{' --quick' if mode == 'quick' else ''}` in {wall / 60:.1f} min "
        f"({platform.machine()}, Python {platform.python_version()}, Taichi CPU, f64, {_cpus()} cores). Material "
        f"throughout: E = {E_MOD / 1e9:g} GPa, rho = {RHO:g} kg/m^3, G_c = {G_C:g} J/m^2, "
        f"thickness {THICK * 1e3:g} mm, "
        f"plane strain, square lattice, m = {M}, partial-area families, lattice calibration, default time step "
        "(safety 0.8 of Eq. 47) unless a row says otherwise; CBPD at nu = 0.3 uses the stretch form of the bond-pair "
        "term (material.pair_term: auto). SI units. Each check's set-up is in the docstring of its function in "
        "`tools/verify.py`; `tests/test_verification.py` asserts the bands on the `--quick` variants. Raw figures: "
        "`results.json`.\n"
    )
    w("## Summary\n")
    L += _summary_rows(res)
    w("")
    if res.get("separation"):
        w("## 1. Separation energy\n")
        w(
            "A bar pulled apart in x across the plane x = 0; only bonds with both ends within (m + 1/4) dx of the "
            "plane can break, so the bar can separate only there; the grips (one horizon deep) move apart row by "
            "row with a velocity that falls along the bar, so that the crack front crosses it at about 100 m/s "
            "instead of running dynamically (a uniformly stretched ligament unzips at 1000-2000 m/s and dissipates "
            "20-45 % more). Band: |D / (G_c h W) - 1| <= "
            f"{BANDS['separation']:.0%}. *Lattice crossing sum*: sum of w_c V_i V_j beta over the bonds that cross "
            "the plane, over G_c h W (a perfect single-plane cut with every bond at w_c; below 1 by PD's surface "
            "effect at the free edges). *Released / criterion*: the dissipated energy over the criterion energy "
            "w_c V_i V_j beta of the bonds that broke. *Other bonds*: broken bonds that do not cross the plane, and "
            "their criterion energy over G_c h W. So D / (G_c h W) = (crossing sum + other) x released / criterion.\n"
        )
        w(
            "| material | dx [mm] | W [mm] | safety | D / (G_c h W) | lattice crossing sum | released / criterion | "
            "other bonds broken | front speed [m/s] | energy balance | wall [s] | verdict |"
        )
        w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
        for r in res["separation"]:
            w(
                f"| {LABEL[r['kind']]} | {r['dx'] * 1e3:g} | {r['width'] * 1e3:g} | {r['safety']} | "
                f"{_fmt(r['ratio'], 4)} | {_fmt(r['crossing_sum_ratio'], 4)} | "
                f"{_fmt(r['released_over_criterion'], 4)} | "
                f"{r['broken_other']} ({_fmt(r['other_criterion_ratio'], 4)}) | {_fmt(r['front_speed'], 0)} | "
                f"{_fmt(100 * r['balance'], 2)} % | {r['wall_s']:.1f} | {_verdict(passes('separation', r))}"
                f"{'' if r['status'] == 'ok' else ' (' + r['status'] + ')'} |"
            )
        if res.get("bond_release"):
            w(
                "\nSingle bonds (`bond_release`): a patch under homogeneous uniaxial stress (strain 1e-3), "
                "each bond of "
                "its central particle removed in turn; the drop of the strain energy over the bond's criterion energy, "
                "for the bond with the largest w_b / w_c (the first to break) and summed over the family:\n"
            )
            w("| material | bonds | first to break | released / criterion, that bond | released / criterion, family |")
            w("|---|---:|---|---:|---:|")
            for r in res["bond_release"]:
                w(
                    f"| {LABEL[r['kind']]} | {r['n_bonds']} | xi = {r['critical_bond']} dx | {r['critical']:.4f} | "
                    f"{r['family']:.4f} |"
                )
        w("")
        for t in _separation_findings(res):
            w(f"* {t}")
        w(f"\n![separation]({figs['separation']})\n")
    if res.get("lefm"):
        w("## 2. LEFM initiation\n")
        w(
            "Single-edge-notched plate, W = 60 mm, H = 2W, a/W about 0.3, uniform traction on the top and bottom "
            "edges (ends free to rotate, Tada's loading), equilibrium by ADR (which breaks no bond) at "
            "sigma_ref = 0.9 sigma_LEFM (the four crack lengths as four plates side by side in one simulation). "
            "Initiation: the largest bond energy / w_c within 2 delta of the tip, R, reaches 1. The problem is "
            "linear elastic, so R is quadratic in the load and sigma_init = sigma_ref / sqrt(R); the column "
            "*quadratic* checks that: a copy of the first plate at 1.2 sigma_ref has R(1.2 sigma_ref) / "
            "(1.44 R(sigma_ref)), which is 1 for an exactly quadratic response. "
            "sigma_LEFM = K_Ic / (sqrt(pi a) F(a/W)), Tada's F, K_Ic = sqrt(G_c E / (1 - nu^2)). Four crack "
            "lengths put the tip at four places within a lattice cell (a = (floor(0.3 W/dx) + f) dx): which "
            "bonds the pre-crack cuts changes in steps of a bond, so the initiation load of one crack length "
            f"carries a lattice scatter; the mean over f is the figure compared. Band: |mean - 1| <= "
            f"{BANDS['lefm']:.0%} and the finer resolution closer to 1.\n"
        )
        w(
            "| material | dx [mm] | a / delta | particles | f = "
            + " | ".join(f"{f}" for f in (0.125, 0.375, 0.625, 0.875))
            + " | mean | quadratic | ADR steps | wall [s] |"
        )
        w("|---|---:|---:|---:|" + "---:|" * 4 + "---:|---:|---:|---:|")
        for r in res["lefm"]:
            rows = r["rows"]
            w(
                f"| {LABEL[r['kind']]} | {r['dx'] * 1e3:g} | {rows[0]['a'] / (M * r['dx']):.1f} | "
                f"{r['n_plate']:,} per plate | "
                + " | ".join(_fmt(row["ratio"], 4) for row in rows)
                + f" | **{_fmt(r['mean_ratio'], 4)}** | {_fmt(r['quadratic'], 5)} | {r['adr_steps']:,}"
                f"{'' if r['converged'] else ' (not converged)'} | {r['wall_s']:.1f} |"
            )
        w("")
        for kind in KINDS:
            rs = sorted((r for r in res["lefm"] if r["kind"] == kind), key=lambda r: -r["dx"])
            if not rs:
                continue
            within = all(passes("lefm", r) for r in rs)
            closer = len(rs) < 2 or abs(rs[-1]["mean_ratio"] - 1) < abs(rs[0]["mean_ratio"] - 1)
            spread = max(r["max_ratio"] - r["min_ratio"] for r in rs)
            w(
                f"* {LABEL[kind]}: mean {' -> '.join(_fmt(r['mean_ratio'], 3) for r in rs)}; within the band "
                f"{_verdict(within)}; finer closer to 1 {_verdict(closer) if len(rs) > 1 else '(one resolution)'}; "
                f"scatter over the tip positions up to {spread:.2f}; the largest ratio of each plate at its tip: "
                f"{'yes' if all(row['global_max_at_tip'] for r in rs for row in r['rows']) else 'no'}."
            )
        w(f"\n![lefm]({figs['lefm']})\n")
    if res.get("dynamic"):
        w("## 3. Dynamic propagation\n")
        r0 = res["dynamic"][0]
        w(
            f"Strip {r0['length'] * 1e3:g} x {r0['height'] * 1e3:g} mm, dx = {r0['dx'] * 1e3:g} mm, fixed grips two "
            "rows deep (unbreakable), pre-crack 1.5 H along the mid-line; the grips pre-stretch the strip "
            "(eps_yy uniform, eps_xx = 0) to a stored energy per unit length G_avail (measured on the ADR-relaxed "
            "PD field: a column midway between tip and far end), then explicit dynamics from rest. Tip: the "
            "largest x of the cracked particles (damage rise above 0.8 x the pre-crack faces' damage) within "
            "2 delta of the axis, connected to the pre-crack tip by gaps of at most 2 delta; sampled every 10 "
            "steps. Speed: least-squares slope over the tips between a0 + H and L - H (*halves*: the same over "
            "each half of that window). Freund's equation of motion G_avail (1 - v/c_R) = G_c gives v_F; with the "
            "measured dissipation per unit crack area Gamma (slope of D over the tip position in the window, per "
            "thickness) instead of G_c, v_F(Gamma). *Flux*: Gamma / G_avail. Energy balance: (U0 - U - K - D) / U0. "
            f"Aim for v / v_F: within {BANDS['freund']:.0%}; bands: halves within {BANDS['steady']:.0%}, v < c_R, "
            f"flux <= 1 + {BANDS['flux']:.0%}.\n"
        )
        w(
            "| material | G_avail / G_c | safety | v [m/s] | v / c_R | halves [m/s] | v_F [m/s] | v / v_F | "
            "Gamma / G_c | v / v_F(Gamma) | flux | energy balance | steps | wall [s] | status |"
        )
        w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
        for r in res["dynamic"]:
            vfg = r.get("ratio_freund_gamma") if r.get("v_freund_gamma", 0) > 0.05 * r["c_R"] else None
            w(
                f"| {LABEL[r['kind']]} | {r['g_avail'] / G_C:.3f} | {r['safety']} | {_fmt(r.get('speed'), 0)} | "
                f"{_fmt(r.get('speed_over_cR'))} | {_fmt(r.get('speed_first_half'), 0)} / "
                f"{_fmt(r.get('speed_second_half'), 0)} | {_fmt(r.get('v_freund'), 0)} | "
                f"{_fmt(r.get('ratio_freund'))} | {_fmt(r.get('gamma_over_Gc'))} | {_fmt(vfg)} | "
                f"{_fmt(r.get('flux_ratio'))} | {_fmt(100 * r['balance'], 2)} % | {r['steps']:,} | {r['wall_s']:.1f} | "
                f"{r['status']} |"
            )
        speeds = ", ".join(f"{LABEL[k]} {elastic(k)['c_R']:.0f} m/s" for k in KINDS)
        w(f"\nc_R: {speeds}.\n")
        for t in _dynamic_findings(res):
            w(f"* {t}")
        w(f"\n![dynamic]({figs['dynamic']})\n")
    if res.get("energy"):
        w("## 4. Energy conservation\n")
        r0 = res["energy"][0]
        w(
            f"Free plate 40 x 20 mm, dx = 1 mm ({r0['n']} particles), a smooth velocity pulse "
            "v_x = 0.5 m/s exp(-((x - 10 mm) / 8 mm)^2) at t = 0 (no loads; strains a tenth of the failure strain), "
            "E = K + U over 10^4 steps (sampled every 10). Drift figure: max |E(t) - E(0)| / E(0); trend: change of "
            "a least-squares line through E over the run (secular drift). Band: max drift <= "
            f"{BANDS['energy']:.0%} at the default step, |trend| <= {BANDS['energy_trend']:.1%}, no bond broken; "
            "velocity Verlet's bounded oscillation is second order, so halving the step should divide the maximum by "
            "about 4 (column *ratio*).\n"
        )
        w(
            "| material | safety | dt [s] | steps | max drift | ratio to half step | trend | broken bonds | wall [s] | "
            "verdict |"
        )
        w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
        for r in res["energy"]:
            half = _pick(res["energy"], kind=r["kind"], safety=r["safety"] / 2)
            ratio = r["max_drift"] / half["max_drift"] if half else None
            w(
                f"| {LABEL[r['kind']]} | {r['safety']} | {r['dt']:.3e} | {r['steps']:,} | {r['max_drift']:.2e} | "
                f"{_fmt(ratio, 2)} | {r['trend']:.1e} | {r['broken_bonds']} | {r['wall_s']:.1f} | "
                f"{_verdict(passes('energy', r))} |"
            )
        w(f"\n![energy]({figs['energy']})\n")
    if res.get("contact_bar"):
        w("## 5. Contact and impactors\n")
        w(
            "A bar in uniaxial strain (all v_y held at 0; E = 70 GPa, nu = 0.25, rho = 2700 kg/m^3, plane strain, "
            "20 mm high) hits a fixed rigid wall (a prescribed impactor) at 5 m/s: the contact lasts the time the "
            "compression wave needs to run to the far end and back, 2 L / c with c = sqrt((lambda + 2 mu) / rho), "
            "and the bar leaves at its impact speed (restitution 1). Band: within 5 % at L = 160 dx and falling "
            "with L / dx (the lattice's end layers and dispersion), restitution above 0.99, balance within 0.5 % "
            "(`bar_on_wall`; `tests/test_contact.py` asserts the 160 dx row).\n"
        )
        w(
            "| dx [mm] | L [mm] | L / dx | particles | contact time [us] | 2 L / c [us] | ratio | restitution "
            "| balance |"
        )
        w("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in sorted(res["contact_bar"], key=lambda r: r["L_over_dx"]):
            w(
                f"| {r['dx'] * 1e3:g} | {r['length'] * 1e3:g} | {r['L_over_dx']:g} | {r['n']:,} | "
                f"{r['contact_time'] * 1e6:.3f} | {r['two_L_over_c'] * 1e6:.3f} | {r['ratio']:.4f} | "
                f"{r['restitution']:.4f} | {r['balance']:.1e} |"
            )
        w("")
    if res.get("contact_discs"):
        r = res["contact_discs"][0]
        w(
            f"Two glass discs (radius 10 mm, dx = 1 mm, {r['n']:,} particles, contact only) colliding at "
            f"{2 * r['speed']:g} m/s closing speed, sampled every 2 us over 80 us (`disc_collision`): largest "
            f"momentum change {r['momentum']:.1e} of the momentum scale (round-off), largest balance error "
            f"{r['balance']:.2%}, closest contact pair {r['closest']:.3f} d_c, the discs rebound at "
            f"{r['rebound']:.2f} of their speed (the rest is left in their vibration).\n"
        )
    studies = _studies(out)
    if studies:
        w("## 6. Convergence studies\n")
        w(
            "Specimen-scale figures against resolution, each study with its own tool, report, tables and plot "
            "(`tools/<study>.py`: minutes to an hour each; `python tools/verify.py --studies DIR` runs them all, "
            "`--quick` the smoke test of each that has one, which the slow tests run). Their claims as the "
            "committed studies measured them; `tests/test_<study>.py` (the kink and LEFM-growth studies: "
            "`tests/test_verification.py`) asserts the met ones and strictly xfails the others.\n"
        )
        w("| study | claim | | measured |")
        w("|---|---|---|---|")
        for name, link, judged in studies:
            for claim, ok, fig in judged:
                w(f"| [{name}]({link}) | {claim} | {'met' if ok else 'not met'} | {fig} |")
        w("")
        for name, link, _ in studies:  # each study's plot (its tables: the linked report)
            png = Path(link).with_suffix(".png")
            if (out / png).is_file():
                w(f"![{name}]({png.as_posix()})\n")
    path = out / "report.md"
    path.write_text("\n".join(L) + "\n")
    meta = {
        "mode": mode,
        "wall_s": wall,
        "machine": platform.machine(),
        "python": platform.python_version(),
        "cores": _cpus(),
    }
    (out / "results.json").write_text(json.dumps({"meta": meta, **_rounded(res)}, default=float))
    return path


#: the convergence studies whose reports (docs/verification/<name>.md and .json) section 6 lists
STUDIES = (
    ("Kalthoff-Winkler crack direction", "kalthoff_convergence"),
    ("glass branching", "glass_convergence"),
    ("notched beam initiation", "beam_convergence"),
    ("mode II and mixed-mode kink", "kink"),
    ("LEFM growth load", "lefm_growth"),
)


def claim_rows(judged) -> str:
    """The rows of a study's claims table, ``| claim | met or not met | measured |``, one line
    each, from its judged claims [(claim, met, figure)]."""
    return "".join(f"| {c} | {'met' if ok else 'not met'} | {fig} |\n" for c, ok, fig in judged)


def claims_table(judged) -> str:
    """A study's claims table: its header and :func:`claim_rows`."""
    return "| claim | | measured |\n|---|---|---|\n" + claim_rows(judged)


#: how ``--studies`` runs each study of ``STUDIES``: (its tool's arguments for the full study,
#: for the quick smoke test or None where there is none); "{dir}" is the study's run folder
STUDY_RUNS = {
    "kalthoff_convergence": (["--run", "{dir}"], ["--run", "{dir}", "--quick", "--only", "m3_dx1", "m3_dx1_q"]),
    "glass_convergence": (["--run", "{dir}"], ["--run", "{dir}", "--quick", "--only", "d1_m3", "d1_m3_q"]),
    "beam_convergence": (["--run", "{dir}"], ["--run", "{dir}", "--only", "beam_A", "beam_A_q"]),
    "kink": (["--series"], None),
    "lefm_growth": ([], None),
}


def run_studies(folder: Path, *, quick: bool, only=None, log=print) -> list:
    """Run the studies (all of ``STUDIES``, or those named ``only``) by their tools, each in a
    process of its own, into ``folder``/<study>; quick: the smoke test of each that has one,
    its report written to ``folder``/<study>.md. Returns [(study, return code or None where
    it was skipped)]; stops at none."""
    import subprocess

    tools = Path(__file__).resolve().parent
    out = []
    for _, name in STUDIES:
        if only and name not in only:
            continue
        full, smoke = STUDY_RUNS[name]
        args = smoke if quick else full
        if args is None:
            log(f"{name}: no quick mode, skipped (run it in full: --studies DIR --study {name})")
            out.append((name, None))
            continue
        args = [x.replace("{dir}", str(Path(folder) / name)) for x in args]
        if quick:
            args += ["--out", str(Path(folder) / f"{name}.md")]
        cmd = [sys.executable, str(tools / f"{name}.py"), *args]
        log(f"{name}: {' '.join(cmd[1:])}")
        rc = subprocess.run(cmd, cwd=tools.parent).returncode
        out.append((name, rc))
    return out


def _studies(out: Path) -> list:
    """[(title, link from ``out``, judged claims)] of the committed study reports found."""
    import os

    folder = Path(__file__).resolve().parent.parent / "docs" / "verification"
    found = []
    for title, name in STUDIES:
        p = folder / f"{name}.json"
        if p.is_file():
            link = os.path.relpath(folder / f"{name}.md", Path(out).resolve())
            found.append((title, link, json.loads(p.read_text()).get("judged") or []))
    return found


def _rounded(obj):
    """Floats to 7 significant digits (results.json stays small; every figure keeps its digits)."""
    if isinstance(obj, dict):
        return {k: _rounded(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_rounded(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(f"{float(obj):.7g}") if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _cpus() -> int:
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--out", default="docs/verification", help="folder of report.md and figures (default: %(default)s)")
    p.add_argument("--quick", action="store_true", help="the small variants of the tests (about a minute)")
    p.add_argument(
        "--only",
        nargs="+",
        choices=("separation", "lefm", "dynamic", "energy", "contact"),
        help="run these checks only (with an OUT/results.json of the same mode: the other checks' results kept)",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite report.md and the figures from OUT/results.json without running anything",
    )
    p.add_argument("--arch", default="cpu")
    p.add_argument("--precision", default="f64", choices=("f64", "f32"))
    p.add_argument("--studies", metavar="DIR", help="run the convergence studies (section 6) into DIR instead")
    p.add_argument("--study", nargs="+", choices=[n for _, n in STUDIES], help="with --studies: these only")
    a = p.parse_args(argv)
    if a.study and not a.studies:
        p.error("--study needs --studies DIR")
    if a.studies:
        done = run_studies(Path(a.studies), quick=a.quick, only=a.study)
        failed = [n for n, rc in done if rc not in (0, None)]
        for n, rc in done:
            print(f"{n}: {'skipped' if rc is None else ('ok' if rc == 0 else f'failed (exit {rc})')}")
        return 1 if failed else 0
    if a.report_only:
        res = json.loads((Path(a.out) / "results.json").read_text())
        meta = res.pop("meta")
        print(f"wrote {write_report(res, Path(a.out), mode=meta['mode'], wall=meta['wall_s'])}")
        return 0
    import cbpd_taichi as cb

    cb.init(a.arch, a.precision)
    t0 = time.time()
    res = run_all(QUICK if a.quick else FULL, a.only)
    mode, wall = ("quick" if a.quick else "full"), time.time() - t0
    old = Path(a.out) / "results.json"
    if a.only and old.is_file():  # the other checks' figures as they were
        prev = json.loads(old.read_text())
        meta = prev.pop("meta")
        if meta["mode"] == mode:
            res = {**prev, **res}
            wall += float(meta["wall_s"])
    path = write_report(res, Path(a.out), mode=mode, wall=wall)
    print(f"wrote {path} ({(time.time() - t0) / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
