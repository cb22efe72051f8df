"""Mode II and mixed mode (issue 24, item 4): the kink angle of a straight crack loaded
quasi-statically in pure shear and in mixed mode, against the maximum-hoop-stress (MTS)
criterion (Erdogan & Sih 1963), written to docs/verification/kink.md.

    python tools/kink.py --series [--out docs/verification/kink.md] [--kinds ...]
    python tools/kink.py --report-only          # kink.md again from kink.json
    python tools/kink.py --kinds bond_based --modes II --dx 1e-3 [--m 3] [--radius 0.03]  # single runs

Set-up (SI units; the material of tools/verify.py: E = 30 GPa, G_c = 100 J/m^2, plane strain,
square lattice, m = 3, partial-area families): a disc of radius R with a straight crack along
the negative x axis, its tip at the origin between two particle rows. The particles of the
outer ring R - delta < r <= R are held at the displacements of the plane-strain Williams
K field (modes I and II, kappa = 3 - 4 nu, nu the material's), times a load factor lambda, and
their bonds never break; the rest is free. Loading is quasi-static and event by event:

1. ADR (cbpd_taichi/adr.py, no bond failure) to equilibrium (relative residual below
   ``tol``) from the K field itself as the first guess;
2. every intact breakable bond's failure ratio R_b = w_bond / w_c (the energy the model's
   failure test uses, ``Observables.bond_ratio`` bond by bond; with ``tension_only`` a
   compressed bond has R_b = 0);
3. if the largest R_b is below 1, the load is raised to where it reaches 1 (the problem is
   linear between breaks, so every displacement is scaled by 1/sqrt(max R_b), times
   1 + 1e-6); then the bonds with R_b >= 1 and within ``batch`` of the largest break (both
   directions); back to 1, until the crack has grown ``grow`` from the tip.

The load never decreases (displacement control on the ring: after a break the ring holds
and the others are relaxed again). The crack is the tracker of cbpd_taichi/analysis.py
(the scene's crack analysis: its origin the pre-crack tip, its direction +x, the
pre-crack's faces excluded), updated after every equilibrium; the kink angle is its
direction over the window ``window`` (in horizons from the tip: the total-least-squares line
through its particles there, ``analysis.window_angle``), counter-clockwise from the crack
line. MTS: theta = 2 atan((K_I - sqrt(K_I^2 + 8 K_II^2)) / (4 K_II)), -70.53 deg in pure
mode II with K_II > 0 (the upper face pushed towards +x): the kink turns to the lower half.

The energy criterion of the model breaks compressed bonds too (``material.tension_only:
false``, the default). In shear the compressed and the stretched bonds of the near-tip field
hold about the same energy, so that criterion has no reason to follow the hoop tension;
the kink check runs with ``tension_only: true`` (a bond breaks only while stretched, what
MTS assumes: a crack opens where the tension is largest); ``--no-tension-only`` runs the
default for comparison.

Only ``main`` starts Taichi; the kernel below is compiled on first use.
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import taichi as ti

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cbpd_taichi.models import bonds  # noqa: E402


def _verify():
    import importlib.util

    spec = importlib.util.spec_from_file_location("cbpd_verify_tool", ROOT / "tools" / "verify.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


V = _verify()
KINDS = V.KINDS
M = V.M

# mode mixes: name -> (K_I, K_II) direction (normalised below)
MODES = {"II": (0.0, 1.0), "mixed": (1.0, 1.0), "I": (1.0, 0.0)}


def mts_angle(k1: float, k2: float) -> float:
    """Maximum-hoop-stress kink angle [deg] (Erdogan & Sih), counter-clockwise from the crack
    line, for K_I >= 0: 2 atan((K_I - sqrt(K_I^2 + 8 K_II^2)) / (4 K_II)); 0 in pure mode I."""
    if k2 == 0:
        return 0.0
    return math.degrees(2 * math.atan((k1 - math.sqrt(k1 * k1 + 8 * k2 * k2)) / (4 * k2)))


def williams(x: np.ndarray, k1: float, k2: float, mu: float, nu: float) -> np.ndarray:
    """Plane-strain displacements [m] of the mode I + II crack-tip field at points ``x`` (n, 2)
    [m], the crack along theta = +-pi, its tip at the origin (kappa = 3 - 4 nu):
    u = K/(2 mu) sqrt(r / 2 pi) f(theta, kappa)."""
    kap = 3 - 4 * nu
    r = np.hypot(x[:, 0], x[:, 1])
    th = np.arctan2(x[:, 1], x[:, 0])
    c = np.sqrt(r / (2 * math.pi)) / (2 * mu)
    ch, sh = np.cos(th / 2), np.sin(th / 2)
    ux = k1 * ch * (kap - 1 + 2 * sh * sh) + k2 * sh * (kap + 1 + 2 * ch * ch)
    uy = k1 * sh * (kap + 1 - 2 * ch * ch) - k2 * ch * (kap - 1 - 2 * sh * sh)
    return np.stack([c * ux, c * uy], axis=1)


def kink_scene(
    kind: str, *, dx: float, radius: float, m: int = M, tension_only: bool = True, lattice_angle: float = 0.0
) -> dict:
    """The disc of radius ``radius`` [m] with its crack from beyond the left edge to the
    origin, between the particle rows y = +-dx/2 (``lattice_angle`` [deg]: the lattice turned
    about the origin instead); the outer ring (one horizon deep) fixed
    (its displacement set by the caller) and unbreakable. ADR."""
    delta = m * dx
    ring = {"type": "annulus", "center": [0.0, 0.0], "r": [radius - delta, radius + dx]}
    mat = V.material(kind)
    mat["tension_only"] = bool(tension_only)
    return {
        "name": f"kink_{kind}",
        "geometry": {
            "shapes": [{"type": "circle", "center": [0.0, 0.0], "radius": radius}],
            "cracks": [{"from": [-radius - 2 * dx, 0.0], "to": [0.0, 0.0]}],
        },
        "lattice": {"type": "square", "dx": dx, "angle": float(lattice_angle), "origin": _origin(dx, lattice_angle)},
        "horizon": {"m": m},
        "material": mat,
        "boundary": [
            {"type": "fixed", "region": ring, "components": ["x", "y"]},
            {"type": "no_fail", "region": ring},
        ],
        "time": {"solver": "adr", "t_end": 1.0, "adr_steps": 1},
    }


def _origin(dx: float, angle: float) -> list:
    """The lattice anchor [m]: the point (dx/2, dx/2) of the lattice's own axes, turned by
    ``angle`` [deg] about the origin (the crack tip), so that at angle 0 the rows lie at
    y = +-dx/2."""
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    return [0.5 * dx * (c - s), 0.5 * dx * (s + c)]


@ti.data_oriented
class BondRatios:
    """w_bond / w_c of every bond (0 for a broken or unbreakable one, and with
    ``tension_only`` for a compressed one): ``Observables.bond_ratio`` bond by bond. Through
    the model's ``bond_energy`` where it has one (its one statement of the failure energy),
    else from the stretch and the bond-pair terms as the model's failure test sums them."""

    def __init__(self, sv):
        self.sv = sv
        self.m = sv.m
        self.own = hasattr(type(sv.m), "bond_energy")
        self.tension_only = bool(sv.spec.material.tension_only)
        self.w_c = float(sv.m.w_c)
        if not self.own:
            self.c_n, self.k_t, self.pair_fail = float(sv.c_n), float(sv.k_t), float(sv.pair_fail)
        self.r = ti.field(sv.real, max(sv.n_bonds, 1))

    @ti.func
    def _ratio(self, p, b):
        sv = self.sv
        out = ti.cast(0.0, sv.real)
        s = ti.cast(0.0, sv.real)
        if ti.static(self.own):
            e_l, s_, il = self.m.bond_energy(p, b)
            out = e_l / (self.w_c * il)
            s = s_
        else:
            up = sv.state.u[p]
            j = sv.ref.col[b]
            xi = sv.ref.xi[b]
            y = xi + sv.state.u[j] - up
            eta = sv.state.u[j] - up
            il = sv.ref.ilen[b]
            s_, _ = bonds.stretch(xi, eta, y, il)
            e_bond = 0.5 * self.c_n * s_ * s_ / il
            if ti.static(self.m.has_pair):
                _, _, q_p, q_j = self.m.bond_terms(p, b, j, xi, eta, y)
                e_bond += self.pair_fail * self.k_t * (q_p + q_j)
            out = e_bond / self.w_c
            s = s_
        return out, s

    @ti.kernel
    def _compute(self):
        sv = self.sv
        for p in range(sv.n):
            for b in range(sv.ref.row_ptr[p], sv.ref.row_ptr[p + 1]):
                out = ti.cast(0.0, sv.real)
                if sv.state.bond[b] == 1:
                    r, s = self._ratio(p, b)
                    out = r
                    if ti.static(self.tension_only):
                        if s <= 0:
                            out = 0.0
                self.r[b] = out

    def __call__(self) -> np.ndarray:
        self.sv.geometry_pass()
        self._compute()
        return self.r.to_numpy()[: self.sv.n_bonds]


def _equilibrate(sv, tol: float, chunk: int, max_steps: int) -> tuple[int, float]:
    """ADR from the current displacement (velocities zeroed) until the relative residual
    (free force norm / reaction norm) is at most ``tol``: (steps, residual)."""
    sv.adr.reset()
    steps = 0
    while True:
        sv.adr_step(chunk)
        steps += chunk
        res = sv.residual()["relative"]
        if res <= tol or steps >= max_steps:
            return steps, res


def kink(
    kind: str,
    mode: str,
    *,
    dx: float,
    radius: float = 0.03,
    m: int = M,
    window_h=(1.0, 3.0),
    grow_h: float = 3.5,
    tension_only: bool = True,
    lattice_angle: float = 0.0,
    tol: float = 1e-4,
    batch: float = 0.02,
    chunk: int = 50,
    max_steps: int = 20000,
    max_events: int = 1500,
    log=None,
) -> dict:
    """One quasi-static kink run (module docstring): disc radius ``radius`` [m], horizon
    m dx, the kink angle over ``window_h`` horizons from the tip, grown to ``grow_h`` horizons
    (or ``max_events`` break events). Returns the angle, MTS, the load at initiation
    (K_eq = sqrt(K_I^2 + K_II^2) over K_Ic), counts and costs."""
    import cbpd_taichi as cb
    from cbpd_taichi import analysis
    from cbpd_taichi.specimen import build_specimen

    t_wall = time.time()
    delta = m * dx
    el = V.elastic(kind)
    k1, k2 = MODES[mode]
    kn = math.hypot(k1, k2)
    k1, k2 = k1 / kn * el["K_Ic"], k2 / kn * el["K_Ic"]
    spec = build_specimen(
        V._validate(kink_scene(kind, dx=dx, radius=radius, m=m, tension_only=tension_only, lattice_angle=lattice_angle))
    )
    sim = cb.Simulation(spec, 1.0)
    sv = sim.solver
    ratios = BondRatios(sv)
    rev = spec.family.rev
    x = spec.x
    lam = 0.5  # below initiation: the first event raises it to the initiation load
    sv.set_displacement(williams(x, lam * k1, lam * k2, el["mu"], el["nu"]))
    d0 = sv.damage().copy()
    tracker = analysis.CrackTracker(
        x,
        spec.family.rows(),
        spec.family.col,
        d0,
        origins=[(0.0, 0.0)],
        directions=[(1.0, 0.0)],
        segments=spec.cracks,
        dx=dx,
        delta=delta,
        threshold=analysis.default_damage_threshold("square", dx, delta),
        angle_windows=[(window_h[0] * delta, window_h[1] * delta)],
        nucleate=False,
    )
    steps_total, events, broken, lam_init, res = 0, 0, 0, None, float("nan")
    length = 0.0
    while events < max_events:
        st, res = _equilibrate(sv, tol, chunk, max_steps)
        steps_total += st
        r = ratios()
        rmax = float(r.max())
        if rmax < 1.0:
            f = (1.0 + 1e-6) / math.sqrt(rmax)
            sv.set_displacement(sv.displacements() * f)
            lam *= f
            r = r * f * f
            rmax = float(r.max())
        if lam_init is None:
            lam_init = lam
        brk = np.flatnonzero((r >= 1.0) & (r >= (1.0 - batch) * rmax))
        state = sv.state.bond.to_numpy()
        state[brk] = 0
        state[rev[brk]] = 0
        sv.state.bond.from_numpy(state)
        sv.sums_stale()
        broken += len(np.unique(np.minimum(brk, rev[brk])))
        events += 1
        tracker.update(float(events), sv.damage())
        c = tracker.cracks[0]
        length = c.length
        if log and events % 10 == 0:
            log(f"  {kind} {mode} dx={dx * 1e3:g}mm event {events}: lam={lam:.4f} length={length / delta:.2f} delta")
        if length >= grow_h * delta:
            break
    # the last breaks relaxed, so that the state saved is an equilibrium
    st, res = _equilibrate(sv, tol, chunk, max_steps)
    steps_total += st
    tracker.update(float(events + 1), sv.damage())
    c = tracker.cracks[0]
    ang = tracker.angles(c)[0]
    mts = mts_angle(k1, k2)
    pts = x[c.members]
    return {
        "kind": kind,
        "mode": mode,
        "dx": dx,
        "m": m,
        "delta": delta,
        "radius": radius,
        "window_m": [window_h[0] * delta, window_h[1] * delta],
        "tension_only": tension_only,
        "lattice_angle": float(lattice_angle),
        "n": int(spec.n),
        "K_I_over_K_II": (k1 / k2) if k2 else None,
        "angle_deg": ang["angle_deg"],
        "n_window": ang["n_particles"],
        "mts_deg": mts,
        "diff_deg": None if ang["angle_deg"] is None else ang["angle_deg"] - mts,
        "K_init_over_K_Ic": lam_init,
        "K_end_over_K_Ic": lam,
        "length_m": float(c.length),
        "events": events,
        "broken_bonds": broken,
        "adr_steps": steps_total,
        "residual": res,
        "grown": bool(c.length >= grow_h * delta),
        "crack_xy": pts.tolist(),
        "wall_s": time.time() - t_wall,
    }


LABEL = V.LABEL
MODE_LABEL = {"II": "pure mode II", "mixed": "mixed, K_I = K_II", "I": "pure mode I"}

# the study: (mode, dx [m], m) at R = 30 mm, for every kind (``--series``)
SERIES = [
    ("II", 1e-3, 3),
    ("II", 7.5e-4, 3),
    ("II", 7.5e-4, 4),
    ("mixed", 1e-3, 3),
    ("mixed", 7.5e-4, 3),
]
RADIUS = 0.03  # [m]
# the lattice-orientation study (``--series``): every kind and load at dx = 1 mm, m = 3, R = 18 mm
# (6 horizons), the lattice turned by each of these angles [deg] about the tip
ORIENT = {"dx": 1e-3, "m": 3, "radius": 0.018, "angles": (0.0, 15.0, 30.0, 45.0, 60.0, 75.0), "modes": ("II", "mixed")}
BAND = 5.0  # [deg] the aim: within 5 deg of MTS at the finest affordable resolution


# what the tables show: the numbers quoted are those of docs/verification/kink.json (check them when it changes)
FINDINGS = [
    "* **Pure mode II is not within 5 deg of MTS at any resolution run on one lattice orientation.** At m = 3 the "
    "path follows a lattice direction: the (1, 2) staircase (-60.4 deg, bond-based and CBPD at nu = 0.3) or a "
    "particle column (-90.0 deg, CBPD at nu = 0.2), and refining dx at fixed R (R / delta 10 -> 13.3) changes "
    "nothing; bond-based PD gives -60.4 deg at R / delta = 6 too. The set-up is self-similar in delta (a first "
    "series with R = 10 delta at dx = 1 and 0.75 mm, CBPD at nu = 0.2, took the same 219 break events to the "
    "same angle at the same K_init), so at fixed m a finer "
    "dx only enlarges R / delta, which the mode II angle does not feel.",
    "* **A finer lattice at the same horizon overshoots.** At m = 4 (delta = 3 mm, dx = 0.75 mm, the finest "
    "affordable: 2-6 min a run) the mode II kink steepens to -82.3 deg (bond-based) and -82.8 deg (CBPD, nu = 0.3), "
    "12 deg past MTS; CBPD at nu = 0.2 stays on its particle column (-90.0 deg). For the first two, m = 3 -> 4 "
    "brackets -70.5 deg rather than approaching it: no convergence can be read off two values of m, and m = 5 or "
    "more (4-10 x the cost) was not affordable here.",
    "* **Averaged over lattice orientations** (six turns of the lattice about the tip, m = 3, R = 6 delta): in "
    "pure mode II CBPD at nu = 0.2 kinks at -74.3 deg on average (3.8 deg past MTS), CBPD at nu = 0.3 at -60.3 "
    "deg and bond-based PD at -58.4 deg (10.2 and 12.1 deg short of MTS); in mixed mode (K_I = K_II, MTS -53.1 "
    "deg) all three are within 3.1 deg (-55.5, -56.3, -55.2 deg). The spreads are 5.5-9.6 deg, so a six-sample "
    "mean carries 2-4 deg of standard error: the orientation means of CBPD at nu = 0.2 (both loads) and of every "
    "model in mixed mode are consistent with MTS within 5 deg; the mode II means of bond-based PD and CBPD at "
    "nu = 0.3 are not (4-5 standard errors short of MTS).",
    "* **Mixed mode on the unturned lattice**: -51.9 deg for both CBPD materials at dx = 1 mm (1.2 deg from MTS), "
    "-47.9 deg for all three at dx = 0.75 mm (5.3 deg short); bond-based -45.8 deg at dx = 1 mm.",
    "* **The failure criterion matters more than the model.** With compressed bonds breaking too (the models' "
    "default, `tension_only: false`) the mode II crack grows along the particle column x = 0 both ways, down into "
    "the tensile lobe of the near-tip field and up into the compressive one (`kink.png`, 'any bond'); the window's "
    "line through both (-90.0, -90.0, +90.3 deg) is no kink angle. The energy criterion cannot tell the two lobes "
    "apart: in shear they hold about the same bond energy. (These three runs stopped at 400 break events, the cap "
    "of an earlier version of the tool, after 2.9-3.2 horizons of growth.)",
    "* **Initiation.** The first bonds to break are the (2, 1) bonds that cross the crack line just ahead of the "
    "tip, stretched by the sliding; the kink forms within the first horizon after. Mode II initiates at "
    "K_II = 0.69-0.89 K_Ic (MTS: K_IIc = 0.866 K_Ic; the energy release rate: 1.0), mixed mode at "
    "K_eq = 0.74-0.82 K_Ic.",
]


def judge(results: list, orientations=()) -> list:
    """(claim, met, figure) of the issue's aim (item 4: within ``BAND`` deg of MTS at the finest
    affordable resolution, for each model and load), from the rows: per material and load, the
    finest run on the unturned lattice with tension-only bonds (smallest dx, then largest m),
    and the mean over the lattice orientations where they were run."""
    out = []
    for kind in KINDS:
        for mode in MODES:
            rs = [
                r
                for r in results
                if r["kind"] == kind
                and r["mode"] == mode
                and r["tension_only"]
                and not r.get("lattice_angle")
                and r["angle_deg"] is not None
            ]
            if rs:
                f = min(rs, key=lambda r: (r["dx"], -r["m"]))
                out.append(
                    (
                        f"{LABEL[kind]}, {MODE_LABEL[mode]}: the kink within {BAND:g} deg of MTS at the finest "
                        f"resolution run (dx = {f['dx'] * 1e3:g} mm, m = {f['m']:g})",
                        abs(f["diff_deg"]) <= BAND,
                        f"{f['angle_deg']:.1f} deg against {f['mts_deg']:.1f} deg: {f['diff_deg']:+.1f} deg",
                    )
                )
            os_ = [r for r in orientations if r["kind"] == kind and r["mode"] == mode and r["angle_deg"] is not None]
            if len(os_) > 1:
                mean = float(np.mean([r["angle_deg"] for r in os_]))
                dm = mean - os_[0]["mts_deg"]
                out.append(
                    (
                        f"{LABEL[kind]}, {MODE_LABEL[mode]}: the mean kink over {len(os_)} lattice orientations "
                        f"(dx = {os_[0]['dx'] * 1e3:g} mm, m = {os_[0]['m']:g}) within {BAND:g} deg of MTS",
                        abs(dm) <= BAND,
                        f"{mean:.1f} deg against {os_[0]['mts_deg']:.1f} deg: {dm:+.1f} deg",
                    )
                )
    return out


def _fmt(v, p=1):
    return "-" if v is None else f"{v:.{p}f}"


def figure(results: list, path: Path) -> None:
    """The crack particles of each run (one panel per kind and mode, every resolution) and
    the MTS direction."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = [k for k in KINDS if any(r["kind"] == k for r in results)]
    modes = [m for m in MODES if any(r["mode"] == m for r in results)]
    fig, axs = plt.subplots(len(modes), len(kinds), figsize=(4 * len(kinds), 4 * len(modes)), squeeze=False)
    marks = ["o", "s", "^", "v", "D"]
    for i, mode in enumerate(modes):
        for j, kind in enumerate(kinds):
            ax = axs[i][j]
            rs = [r for r in results if r["kind"] == kind and r["mode"] == mode]
            for k, r in enumerate(rs):
                p = np.array(r["crack_xy"]).reshape(-1, 2) * 1e3
                ax.plot(
                    p[:, 0],
                    p[:, 1],
                    marks[k % len(marks)],
                    ms=3,
                    mfc="none",
                    label=f"dx {r['dx'] * 1e3:g} mm, m {r['m']}{'' if r['tension_only'] else ', any bond'}: "
                    f"{_fmt(r['angle_deg'])} deg",
                )
            if rs:
                t = math.radians(rs[0]["mts_deg"])
                ax.plot(
                    [0, 12 * math.cos(t)], [0, 12 * math.sin(t)], "k--", lw=1, label=f"MTS {rs[0]['mts_deg']:.1f} deg"
                )
            ax.plot([-6, 0], [0, 0], "k-", lw=3)
            ax.set_xlim(-6, 12)
            ax.set_ylim(-14, 4)
            ax.set_aspect("equal")
            ax.grid(alpha=0.3)
            ax.set_title(f"{LABEL[kind]}, {MODE_LABEL[mode]}", fontsize=9)
            ax.set_xlabel("x [mm]")
            ax.set_ylabel("y [mm]")
            ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_md(results: list, path: Path, *, wall: float, orientations=(), notes=()) -> Path:
    """docs/verification/kink.md: the method, the table (angle vs dx vs MTS), the findings."""
    import platform

    path.parent.mkdir(parents=True, exist_ok=True)
    png = path.with_suffix(".png")
    figure(results, png)
    L = []
    w = L.append
    w("# Mode II and mixed mode: the kink angle against MTS\n")
    w(
        "Written by `python tools/kink.py --series` (or `--report-only`, from `kink.json`); the runs took "
        f"{wall / 60:.1f} min in all ({platform.machine()}, Python "
        f"{platform.python_version()}, Taichi CPU, f64, 2 cores shared with other work; do not edit by hand). "
        "Raw figures: `kink.json`; crack paths: `kink.png`. Material as in `report.md`: E = 30 GPa, "
        "G_c = 100 J/m^2, plane strain, square lattice, partial-area families; CBPD at nu = 0.2 (rotation form "
        "of the bond-pair term), CBPD at nu = 0.3 (stretch form, the default above nu = 1/4), bond-based PD at its "
        "fixed nu = 1/4 (plane strain).\n"
    )
    w("## Set-up\n")
    w(
        f"A disc of radius R = {RADIUS * 1e3:g} mm with a straight crack along the negative x axis, its tip at "
        "the origin between two particle rows. The particles of the outer ring (one horizon deep) are held at the "
        "plane-strain Williams displacements of the mode I + II crack-tip field, "
        "u = K/(2 mu) sqrt(r/2 pi) f(theta, kappa), kappa = 3 - 4 nu, times a load factor, and their bonds never "
        "break. Quasi-static loading, event by event: ADR (no bond failure) to a relative residual of 1e-4; the "
        "failure ratio w_bond / w_c of every bond (the energy the model's failure test uses); if none reaches 1 "
        "the load is raised to where the largest does (the problem is linear between breaks: every displacement "
        "is scaled); the bonds at or above 1 and within 2 % of the largest break; repeat until the crack has grown "
        "3.5 horizons. Bonds break only while stretched (`material.tension_only: true`): MTS is a tension "
        "criterion, and the energy criterion on its own breaks compressed bonds as readily in a shear field. "
        "The crack is the crack tracker of `cbpd_taichi/analysis.py` (origin the pre-crack tip, the pre-crack "
        "faces excluded); the **kink angle** is the direction of the total-least-squares line through its "
        "particles 1-3 horizons from the tip (`analysis.window_angle`), counter-clockwise from the crack line. "
        "MTS (Erdogan & Sih): theta = 2 atan((K_I - sqrt(K_I^2 + 8 K_II^2)) / (4 K_II)); K_II > 0 pushes the upper "
        "face towards +x, so the kink turns down: -70.53 deg in pure mode II, -53.13 deg at K_I = K_II. "
        "*K_init / K_Ic*: K_eq = sqrt(K_I^2 + K_II^2) at the first break over sqrt(G_c E'). With m fixed and R "
        "fixed in horizons the problem is self-similar (the same angle at every dx), so the resolution series "
        "keeps R fixed in millimetres: a finer dx is a larger R / delta; a larger m is a finer lattice at the "
        "same horizon.\n"
    )
    w("## Results\n")
    w(
        "Difference: measured minus MTS (positive: the kink is shallower than MTS's). *Grown*: the crack length "
        "(along the crack, from the tip) at the end, in horizons; *stopped*: the run reached its cap of break events "
        "before 3.5 horizons, so the window holds less than it should. *Events*: equilibria with breaks; *wall*: "
        "the run's wall time (compile included) on the shared 2-core CPU.\n"
    )
    w(
        "| material | load | bonds break | dx [mm] | m | delta [mm] | R / delta | particles | kink angle [deg] | "
        "MTS [deg] | difference [deg] | within 5 deg | grown [delta] | K_init / K_Ic | events | ADR steps | wall [s] |"
    )
    w("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|")
    for r in results:
        ok = r["diff_deg"] is not None and abs(r["diff_deg"]) <= BAND
        w(
            f"| {LABEL[r['kind']]} | {MODE_LABEL[r['mode']]} | {'stretched' if r['tension_only'] else 'any'} | "
            f"{r['dx'] * 1e3:g} | {r['m']} | {r['delta'] * 1e3:g} | "
            f"{r['radius'] / r['delta']:.1f} | {r['n']} | {_fmt(r['angle_deg'])} | {r['mts_deg']:.1f} | "
            f"{_fmt(r['diff_deg'])} | {'yes' if ok else '**no**'} | "
            f"{r['length_m'] / r['delta']:.1f}{'' if r['grown'] else ' (stopped)'} | "
            f"{r['K_init_over_K_Ic']:.3f} | {r['events']} | "
            f"{r['adr_steps']} | {r['wall_s']:.0f} |"
        )
    w("")
    w("## Trend\n")
    w(
        "Per material and load (bonds breaking only while stretched): the kink angle at m = 3 over dx (R / delta "
        "growing), then at the larger m where run (the same horizon, a finer lattice).\n"
    )
    for kind in KINDS:
        for mode in MODES:
            rs = [r for r in results if r["kind"] == kind and r["mode"] == mode and r["tension_only"]]
            if not rs:
                continue
            m3 = sorted((r for r in rs if r["m"] == M), key=lambda r: -r["dx"])
            hi = [r for r in rs if r["m"] != M]
            txt = " -> ".join(f"{_fmt(r['angle_deg'])} (dx {r['dx'] * 1e3:g} mm)" for r in m3)
            if hi:
                txt += "; " + ", ".join(f"m = {r['m']}, dx {r['dx'] * 1e3:g} mm: {_fmt(r['angle_deg'])}" for r in hi)
            w(f"* {LABEL[kind]}, {MODE_LABEL[mode]} (MTS {rs[0]['mts_deg']:.1f} deg): {txt}.")
    w("")
    if orientations:
        o = orientations[0]
        w("## Lattice orientation\n")
        w(
            f"The square lattice has preferred directions (its bonds at 0, 26.6, 45, 63.4, 90 deg, ...): at m = "
            f"{o['m']} the path follows one of them. The same problem at dx = {o['dx'] * 1e3:g} mm, "
            f"R = {o['radius'] * 1e3:g} mm ({o['radius'] / o['delta']:g} horizons) with the lattice turned about the "
            "tip by each angle: the kink angle at each, their mean and spread (sample standard deviation), and "
            "the mean's difference from MTS. A kink the lattice sets moves with the lattice; what is left in the mean "
            "is the model's.\n"
        )
        angs = sorted({r["lattice_angle"] for r in orientations})
        w(
            "| material | load | "
            + " | ".join(f"{g:g} deg" for g in angs)
            + " | mean [deg] | spread [deg] | MTS [deg] | mean - MTS [deg] | within 5 deg |"
        )
        w("|---|---|" + "---:|" * len(angs) + "---:|---:|---:|---:|---|")
        for kind in KINDS:
            for mode in MODES:
                rs = [r for r in orientations if r["kind"] == kind and r["mode"] == mode]
                if not rs:
                    continue
                by = {r["lattice_angle"]: r["angle_deg"] for r in rs}
                vals = np.array([v for v in by.values() if v is not None], float)
                mean = float(vals.mean()) if len(vals) else None
                sd = float(vals.std(ddof=1)) if len(vals) > 1 else None
                mts = rs[0]["mts_deg"]
                dm = None if mean is None else mean - mts
                ok = dm is not None and abs(dm) <= BAND
                cells = " | ".join(_fmt(by.get(g)) for g in angs)
                w(
                    f"| {LABEL[kind]} | {MODE_LABEL[mode]} | {cells} | {_fmt(mean)} | {_fmt(sd)} | {mts:.1f} | "
                    f"{_fmt(dm)} | {'yes' if ok else '**no**'} |"
                )
        w("")
    judged = judge(results, orientations)
    if judged:
        w("## The issue's targets\n")
        w(V.claims_table(judged))
    if notes:
        w("## Findings\n")
        L += notes
        w("")
    path.write_text("\n".join(L) + "\n")
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    p.add_argument("--modes", nargs="+", default=["II", "mixed"], choices=list(MODES))
    p.add_argument("--dx", nargs="+", type=float, default=[1e-3])
    p.add_argument("--radius", type=float, default=0.03)
    p.add_argument("--m", type=int, default=M)
    p.add_argument("--lattice-angles", nargs="+", type=float, default=[0.0])
    p.add_argument("--no-tension-only", action="store_true")
    p.add_argument("--json", default=None)
    p.add_argument("--series", action="store_true", help="the study of SERIES, written to --out")
    p.add_argument("--out", default=str(ROOT / "docs" / "verification" / "kink.md"))
    p.add_argument("--report-only", action="store_true", help="rewrite --out from its kink.json")
    a = p.parse_args(argv)
    out_md = Path(a.out)
    raw = out_md.with_suffix(".json")
    if a.report_only:
        d = json.loads(raw.read_text())
        d["judged"] = [list(j) for j in judge(d["runs"], d.get("orientations", ()))]
        raw.write_text(json.dumps(d))
        md = write_md(d["runs"], out_md, wall=d["wall_s"], orientations=d.get("orientations", ()), notes=FINDINGS)
        print(f"wrote {md}")
        return 0
    import cbpd_taichi as cb

    cb.init("cpu", "f64")
    t0 = time.time()
    if a.series:
        runs, orient = [], []

        def save():
            judged = [list(j) for j in judge(runs, orient)]
            raw.write_text(
                json.dumps({"runs": runs, "orientations": orient, "wall_s": time.time() - t0, "judged": judged})
            )

        for mode, dx, m in SERIES:
            for kind in a.kinds:
                r = kink(kind, mode, dx=dx, radius=RADIUS, m=m, log=print)
                print({k: v for k, v in r.items() if k != "crack_xy"}, flush=True)
                runs.append(r)
                save()
        for kind in a.kinds:  # the models' default criterion, compressed bonds breaking too, for comparison
            r = kink(kind, "II", dx=ORIENT["dx"], radius=ORIENT["radius"], m=ORIENT["m"], tension_only=False)
            print({k: v for k, v in r.items() if k != "crack_xy"}, flush=True)
            runs.append(r)
            save()
        for kind in a.kinds:
            for mode in ORIENT["modes"]:
                for g in ORIENT["angles"]:
                    r = kink(kind, mode, dx=ORIENT["dx"], radius=ORIENT["radius"], m=ORIENT["m"], lattice_angle=g)
                    print({k: v for k, v in r.items() if k != "crack_xy"}, flush=True)
                    orient.append(r)
                    save()
        md = write_md(runs, out_md, wall=time.time() - t0, orientations=orient, notes=FINDINGS)
        print(f"wrote {md}")
        return 0
    out = []
    for kind in a.kinds:
        for mode in a.modes:
            for dx, ang in ((d, g) for d in a.dx for g in a.lattice_angles):
                r = kink(
                    kind,
                    mode,
                    dx=dx,
                    radius=a.radius,
                    m=a.m,
                    tension_only=not a.no_tension_only,
                    lattice_angle=ang,
                    log=print,
                )
                print({k: v for k, v in r.items() if k != "crack_xy"}, flush=True)
                out.append(r)
                if a.json:  # after every run, so that a long series keeps what it has
                    Path(a.json).write_text(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
