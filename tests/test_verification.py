"""Verification against fracture mechanics (issue 11, item 3): the small variants of the four
checks of ``tools/verify.py`` (which writes docs/verification/report.md), each asserting the
band the issue sets. The set-ups live in the tool (imported from its file, so the report and
these tests cannot drift apart); SI units. Every check runs for CBPD at nu = 0.2 and 0.3
(plane strain) and for bond-based PD.

How each test fails (what it guards):

* separation: the dissipated energy of a bar separated across one plane leaves G_c h W +-5 %
  when the critical energy w_c is mis-calibrated, when breaking a bond releases more or less
  energy than its criterion allows (the bond-pair part; tested on its own on single bonds),
  when bonds off the crack plane break, or when the energy booked at a break is not the
  energy the bond took out;
* LEFM: the initiation load of an edge crack leaves sigma_LEFM +-15 % (Tada's K_I = K_Ic)
  when the near-tip bond energies do not follow the K field, or the largest bond energy is
  not at the tip; the slow test also fails when refining the lattice moves away from LEFM;
* LEFM growth: the load at which the crack has grown by two horizons leaves sigma_LEFM +-12 %,
  or depends on where the tip sits within a cell (two offsets more than 0.04 apart);
* dynamic: the crack in a pre-stretched strip does not reach a steady speed (10 %), runs at
  or above c_R, takes more energy than the strip supplies (energy created at breaking
  bonds), or misses Freund's equation of motion by more than 20 %;
* energy: an undamaged plate's total energy drifts (a force that is not the gradient of the
  energy, a wrong kick), or its bounded oscillation exceeds 1 % at the default step, or is
  not second order in dt;
* kink (``tools/kink.py``, issue 24 item 4, docs/verification/kink.md): a crack in a mode II
  K field does not turn towards the MTS direction (-70.5 deg) within the band measured at the
  coarse resolution (a straight crack, as a mode I load gives, misses it by 70 deg), a mode I
  load does not grow straight, the K field or the MTS formula is wrong, or the bond-by-bond
  failure ratio the quasi-static loop breaks by is not the solver's.
"""

from __future__ import annotations

import functools
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import load_tool, study_targets

ROOT = Path(__file__).resolve().parents[1]


V = load_tool("verify")
K = load_tool("kink")
KINDS = V.KINDS
BANDS = V.BANDS
Q = V.QUICK  # the sizes below are the tool's --quick variants


def _summary(r: dict) -> dict:
    return {k: v for k, v in r.items() if k not in ("history", "rows")}


# ----------------------------------------------------------------------------- closed forms used


def test_tada_factor_and_rayleigh_speed_match_the_handbooks():
    """The reference values the checks compare with: Tada's F is 1.122 for a short edge crack
    and 2.83 at a/W = 0.5 (Tada, Paris & Irwin 2.10); c_R / c_s = sqrt(2 - 2 / sqrt(3)) at
    nu = 1/4 (Rayleigh's closed form), and Viktorov's (0.87 + 1.12 nu) / (1 + nu) within 0.2 %
    at nu = 0.2 and 0.3."""
    assert V.tada_sen_F(1e-4) == pytest.approx(1.122, abs=2e-3)
    assert V.tada_sen_F(0.5) == pytest.approx(2.83, abs=5e-3)
    el = V.elastic("bond_based")
    assert el["c_R"] / el["c_s"] == pytest.approx(math.sqrt(2 - 2 / math.sqrt(3)), rel=1e-9)
    for kind in ("cbpd_nu0.2", "cbpd_nu0.3"):
        el = V.elastic(kind)
        assert el["c_R"] / el["c_s"] == pytest.approx((0.87 + 1.12 * el["nu"]) / (1 + el["nu"]), rel=2e-3)


def test_crack_tip_follows_the_connected_crack_only():
    """The tip of the dynamic check ignores damage that is not connected to the crack."""
    import numpy as np

    x = np.stack([np.arange(0.0, 0.1, 0.001), np.full(100, 0.02)], axis=1)
    cracked = x[:, 0] < 0.05
    cracked[80] = True  # an isolated damaged particle 30 mm ahead
    tip = V.crack_tip(x, cracked, y_axis=0.02, band=0.006, start=0.03, gap=0.006)
    assert tip == pytest.approx(0.049)
    assert V.crack_tip(x, x[:, 0] < 0.0, y_axis=0.02, band=0.006, start=0.03, gap=0.006) == 0.03


# ----------------------------------------------------------------------------- 1. separation


@pytest.mark.parametrize("kind", KINDS)
def test_separation_dissipates_gc_times_area(kind):
    """A bar pulled apart slowly across one plane dissipates G_c h W within 5 %."""
    c = Q["separation"]
    ((width, safety),) = c["runs"]
    r = V.separation(kind, dx=c["dx"], width=width, front_speed=c["front_speed"], safety=safety)
    print(_summary(r))
    assert r["status"] == "ok", _summary(r)
    assert r["broken_crossing"] == r["n_crossing"]  # separated across x = 0
    assert abs(r["ratio"] - 1) <= BANDS["separation"], _summary(r)


@pytest.mark.parametrize("kind", KINDS)
def test_a_breaking_bond_releases_the_energy_its_criterion_counts(kind):
    """The root of the separation check: w_c is calibrated so that a straight crack cut
    through bonds that each take w_c out dissipates G_c. Summed over a family under
    homogeneous uniaxial stress, the strain energy that removing each bond releases must
    equal its criterion energy (5 %, the separation band); exact for bond-based PD."""
    r = V.bond_release(kind)
    print({k: r[k] for k in ("critical_bond", "critical", "family")})
    assert abs(r["family"] - 1) <= BANDS["separation"], r["family"]
    assert abs(r["critical"] - 1) <= BANDS["separation"], r["critical"]


# ----------------------------------------------------------------------------- 2. LEFM initiation


@pytest.mark.parametrize("kind", KINDS)
def test_edge_crack_initiates_at_k_ic(kind):
    """Coarse lattice (dx = 2 mm, a / delta = 3): the mean initiation load over four tip
    positions within a cell is sigma_LEFM within 15 %; the largest bond energy is at the tip;
    R is quadratic in the load (a copy of a plate at 1.2 x its load has 1.44 x its R, 1 %)."""
    ((dx, _),) = Q["lefm"]["runs"]
    r = V.lefm_initiation(kind, dx=dx, width=Q["lefm"]["width"], check_quadratic=True)
    print(_summary(r), [(row["f"], round(row["ratio"], 4)) for row in r["rows"]])
    assert r["converged"]
    assert all(row["global_max_at_tip"] for row in r["rows"])
    assert r["quadratic"] == pytest.approx(1.0, abs=0.01)
    assert abs(r["mean_ratio"] - 1) <= BANDS["lefm"], _summary(r)


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_edge_crack_initiation_approaches_lefm_on_refinement(kind):
    """dx = 2 mm and 1 mm (a / delta = 3 and 6): both within 15 %, the finer closer to 1."""
    coarse, fine = (
        V.lefm_initiation(kind, dx=dx, width=V.FULL["lefm"]["width"], check_quadratic=False)
        for dx, _ in V.FULL["lefm"]["runs"]
    )
    assert coarse["dx"] > fine["dx"]
    print(coarse["mean_ratio"], fine["mean_ratio"])
    for r in (coarse, fine):
        assert abs(r["mean_ratio"] - 1) <= BANDS["lefm"], _summary(r)
    assert abs(fine["mean_ratio"] - 1) < abs(coarse["mean_ratio"] - 1)


# LEFM growth (issue 24 item 5): the load at which the crack has grown by 2 delta, not onset
GROWTH_BAND = 0.12  # |mean growth load / sigma_LEFM - 1|
GROWTH_SPREAD = 0.04  # max - min over tip offsets within a cell


@pytest.mark.slow
def test_edge_crack_grows_at_k_ic_wherever_the_tip_sits_in_its_cell():
    """Coarse lattice (dx = 2 mm, a / delta = 3), CBPD nu = 0.2, tip offsets 0 and 1/2 of a
    cell: loaded quasi-statically (ADR relax, break, repeat; ``V.lefm_growth``) until the
    crack has grown by 2 delta, the mean load is sigma_LEFM within 12 % and the two offsets
    agree within 0.04 (measured 1.090 and 1.095, res_tol 1e-3, in a run of four offsets;
    1.077 and 1.090 with res_tol 1e-4 and fine steps throughout; onset is 1.000 and 0.915
    at these offsets; docs/verification/lefm_growth.md). The band: a / delta = 3
    leaves a process zone of about a horizon at a 18 mm notch, so the coarse growth load
    sits some 5-10 % above LEFM; 12 % keeps that with a margin of 4 %. It fails when the
    toughness the bonds carry is wrong: the elastic state is linear and a bond breaks where
    its energy, quadratic in the load, exceeds w_c, so scaling w_c by c scales every load of
    the ladder by sqrt(c) (to within one load step, 0.01): w_c halved gives about
    1.08 / sqrt(2) = 0.76, doubled 1.53, both outside. It also fails when the growth load
    depends on where the tip sits in its cell as onset does."""
    r = V.lefm_growth("cbpd_nu0.2", dx=2e-3, width=Q["lefm"]["width"], offsets=(0.0, 0.5), res_tol=1e-3)
    print(_summary(r), [(row["f"], round(row["onset_ratio"], 4), round(row["ratio"], 4)) for row in r["rows"]])
    assert r["status"] == "ok", _summary(r)
    assert abs(r["mean_ratio"] - 1) <= GROWTH_BAND, _summary(r)
    assert r["spread"] <= GROWTH_SPREAD, _summary(r)
    # past onset: every crack grew at a load above the one its first bond broke at
    assert all(row["ratio"] > row["onset_ratio"] for row in r["rows"])


# ----------------------------------------------------------------------------- 3. dynamic propagation


@functools.cache
def _strip(kind: str) -> dict:
    c = Q["dynamic"]
    ((load, safety),) = c["runs"]
    r = V.dynamic_propagation(kind, dx=c["dx"], height=c["height"], length=c["length"], load=load, safety=safety)
    print(_summary(r))
    return r


@pytest.mark.parametrize("kind", KINDS)
def test_strip_crack_runs_steadily_below_rayleigh_speed(kind):
    r = _strip(kind)
    assert r["status"] == "ok", _summary(r)
    assert abs(r["speed_first_half"] / r["speed_second_half"] - 1) <= BANDS["steady"], _summary(r)
    assert 0 < r["speed"] < r["c_R"]


@pytest.mark.parametrize("kind", KINDS)
def test_strip_crack_takes_no_more_energy_than_the_strip_supplies(kind):
    """Steady state: dissipation per unit crack area Gamma + wake energy = G_avail, so
    Gamma <= G_avail; a larger Gamma is energy created where bonds break (2 %: the run
    gate's energy tolerance)."""
    r = _strip(kind)
    assert r["status"] == "ok", _summary(r)
    assert r["flux_ratio"] <= 1 + BANDS["flux"], _summary(r)


@pytest.mark.xfail(
    strict=True,
    reason="measured: PD strip cracks run at 1.4-2.5 x the speed Freund's "
    "G_avail (1 - v/c_R) = G_c gives (docs/verification/report.md, section 3: in a strip under "
    "fixed grips the flux to a steady tip is G_avail at any speed, so the equation of motion of a "
    "crack in an unbounded body does not select the speed); strict: a pass is news",
)
@pytest.mark.parametrize("kind", KINDS)
def test_strip_crack_speed_against_freund(kind):
    """Freund's equation of motion G_avail (1 - v / c_R) = G_c: steady speed within 20 % (the
    issue's aim; docs/verification/report.md, section 3, says why a steady crack in a strip
    under fixed grips need not follow it, and what the flux test above checks instead)."""
    r = _strip(kind)
    assert r["status"] == "ok", _summary(r)
    assert abs(r["ratio_freund"] - 1) <= BANDS["freund"], _summary(r)


# ----------------------------------------------------------------------------- 4. energy conservation


@pytest.mark.parametrize("kind", KINDS)
def test_energy_of_an_undamaged_plate_is_conserved_after_a_pulse(kind):
    """10^4 steps at the default step: max |E - E0| / E0 <= 1 %, secular trend <= 0.1 %."""
    r = V.energy_conservation(kind, steps=Q["energy"]["steps"], safety=Q["energy"]["safeties"][0])
    print(_summary(r))
    assert r["status"] == "ok" and r["broken_bonds"] == 0
    assert r["steps"] == Q["energy"]["steps"]
    assert r["max_drift"] <= BANDS["energy"], _summary(r)
    assert abs(r["trend"]) <= BANDS["energy_trend"], _summary(r)


def test_energy_oscillation_is_second_order_in_dt():
    """Velocity Verlet: halving dt divides the bounded energy oscillation by about 4
    (first order would give 2, a drift would not fall); 1000 steps at dt and 2000 at dt/2."""
    full = V.energy_conservation("cbpd_nu0.2", steps=1000, safety=0.8)
    half = V.energy_conservation("cbpd_nu0.2", steps=2000, safety=0.4)
    ratio = full["max_drift"] / half["max_drift"]
    print(full["max_drift"], half["max_drift"], ratio)
    assert 3.0 <= ratio <= 5.3
    assert math.isfinite(full["trend"]) and math.isfinite(half["trend"])


# ----------------------------------------------------------------------------- 5. kink angle (mode II)


def test_mts_kink_angles_and_williams_field():
    """MTS (Erdogan & Sih): -70.53 deg in pure mode II, -53.13 deg at K_I = K_II, 0 in mode I;
    the Williams field's face displacements at theta = +-pi: opening +-K_I/(2 mu)
    sqrt(r/2 pi) (kappa + 1), sliding +-K_II/(2 mu) sqrt(r/2 pi) (kappa + 1), and continuity
    ahead of the tip."""
    import numpy as np

    assert K.mts_angle(0.0, 1.0) == pytest.approx(-math.degrees(2 * math.atan(1 / math.sqrt(2))), abs=1e-9)
    assert K.mts_angle(0.0, 1.0) == pytest.approx(-70.53, abs=0.01)
    assert K.mts_angle(1.0, 1.0) == pytest.approx(-53.13, abs=0.01)
    assert K.mts_angle(1.0, 0.0) == 0.0
    mu, nu, r = 12e9, 0.25, 1e-3
    amp = math.sqrt(r / (2 * math.pi)) / (2 * mu) * (3 - 4 * nu + 1)
    faces = np.array([[-r, 1e-15], [-r, -1e-15]])
    u1 = K.williams(faces, 1.0, 0.0, mu, nu)
    u2 = K.williams(faces, 0.0, 1.0, mu, nu)
    assert u1[:, 1] == pytest.approx([amp, -amp], rel=1e-9)
    assert u1[:, 0] == pytest.approx([0.0, 0.0], abs=1e-9 * amp)
    assert u2[:, 0] == pytest.approx([amp, -amp], rel=1e-9)
    assert u2[:, 1] == pytest.approx([0.0, 0.0], abs=1e-9 * amp)
    ahead = np.array([[r, 1e-12], [r, -1e-12]])
    for k1, k2 in ((1.0, 0.0), (0.0, 1.0)):
        u = K.williams(ahead, k1, k2, mu, nu)
        assert u[0] == pytest.approx(u[1], abs=1e-6 * amp)


@pytest.mark.parametrize("kind", KINDS)
def test_kink_bond_ratios_are_the_solvers(kind):
    """The quasi-static loop breaks by each bond's w_bond / w_c: its largest over a particle's
    bonds is Solver.bond_energy_ratio (energy criterion; 1e-9) in the K field."""
    import numpy as np

    import cbpd_taichi as cb
    from cbpd_taichi.specimen import build_specimen

    spec = build_specimen(V._validate(K.kink_scene(kind, dx=1e-3, radius=0.012, tension_only=False)))
    sim = cb.Simulation(spec, 1.0)
    el = V.elastic(kind)
    sim.solver.set_displacement(K.williams(spec.x, 0.3 * el["K_Ic"], el["K_Ic"], el["mu"], el["nu"]))
    rb = K.BondRatios(sim.solver)()
    per = np.zeros(spec.n)
    np.maximum.at(per, spec.family.rows(), rb)
    ref = sim.solver.bond_energy_ratio()
    assert ref.max() > 0.1
    assert per == pytest.approx(ref, rel=1e-9, abs=1e-12)


KINK_REPORT = ROOT / "docs" / "verification" / "kink.json"
KINK_STORED = json.loads(KINK_REPORT.read_text()) if KINK_REPORT.is_file() else {"runs": [], "judged": []}


def test_the_kink_study_s_claims_are_the_tools_reading_of_its_runs():
    """docs/verification/kink.json: every material and both loads run, and the judged claims are
    what ``tools/kink.py`` computes from the stored runs (a claim edited by hand fails)."""
    runs = KINK_STORED["runs"]
    assert {(r["kind"], r["mode"]) for r in runs} == {(k, m) for k in K.KINDS for m in ("II", "mixed")}
    assert [list(j) for j in K.judge(runs, KINK_STORED.get("orientations", ()))] == KINK_STORED["judged"]


@pytest.mark.parametrize("claim,met,figure", study_targets(KINK_STORED["judged"]))
def test_each_kink_target_of_the_study(claim, met, figure):
    """Issue 24 item 4's aim (within 5 deg of MTS), per model and load, as the committed study
    measured it: asserted where met, strictly xfailed with the figure where not."""
    assert met, f"{claim}: {figure}"


@pytest.mark.slow
def test_the_studies_run_from_verify_in_quick_mode_and_mirror_notches_give_mirror_cracks(tmp_path):
    """``tools/verify.py --studies DIR --quick``: each study tool's smoke test in a process of its
    own (Kalthoff-Winkler at dx = 2 mm, 40 us; glass at dx = 1 mm; the beam at dx = 2 mm; each
    with its pre-crack as given and moved by dx/4), each report written to DIR with its rows and
    the committed ones untouched; the studies without a quick mode (kink, LEFM growth) named as
    skipped. The unmoved Kalthoff notches are mirror images about y = 100 mm on the lattice, so
    the two cracks must be mirror images (their 5-25 mm directions equal to 1e-6 deg), which a
    pre-crack rule that cut the two notches differently breaks."""
    committed = {p.name: p.read_bytes() for p in (ROOT / "docs" / "verification").glob("*_convergence.*")}
    p = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "verify.py"), "--studies", str(tmp_path), "--quick"],
        capture_output=True,
        text=True,
        timeout=900,
        cwd=ROOT,
    )
    assert p.returncode == 0, p.stderr[-3000:] + p.stdout[-3000:]
    for name in ("kink", "lefm_growth"):
        assert f"{name}: skipped" in p.stdout
    assert committed == {p.name: p.read_bytes() for p in (ROOT / "docs" / "verification").glob("*_convergence.*")}
    rows = {}
    for name, labels in (
        ("kalthoff_convergence", {"m3_dx1", "m3_dx1_q"}),
        ("glass_convergence", {"d1_m3", "d1_m3_q"}),
        ("beam_convergence", {"beam_A", "beam_A_q"}),
    ):
        assert f"{name}: ok" in p.stdout
        data = json.loads((tmp_path / f"{name}.json").read_text())
        rows[name] = {r["label"]: r for r in data["rows"]}
        assert set(rows[name]) == labels, name
        assert all(abs(r["energy_balance_error"]) < 0.01 for r in data["rows"]), name
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
    r = rows["kalthoff_convergence"]["m3_dx1"]
    assert r["dx"] == 0.002 and r["angle_lower"] is not None, r
    assert abs(r["mirror_diff"]) < 1e-6, r
    assert r["t_crack_init"] is not None and 5e-6 < r["t_crack_init"] < 40e-6
    text = (tmp_path / "kalthoff_convergence.md").read_text()
    assert "QUICK MODE" in text and re.search(r"\| m3_dx1 \| 2 \| 3 \|", text)
    b = rows["beam_convergence"]["beam_A"]
    assert b["dx"] == 0.002 and b["t_crack_init"] is not None
    assert all(r["t_crack_init"] is not None for r in rows["glass_convergence"].values())


LG = load_tool("lefm_growth")
LG_RUNS = LG.load_runs(ROOT / "docs" / "verification" / "lefm_growth.json")
LG_STORED = json.loads((ROOT / "docs" / "verification" / "lefm_growth.json").read_text())


def test_the_lefm_growth_study_s_claims_are_the_tools_reading_of_its_runs():
    """docs/verification/lefm_growth.json: three resolutions of CBPD (nu = 0.2) at m = 3 and one
    at m = 4 on the horizon of the coarsest (delta = 6 mm), four tip offsets each, and the judged
    claims are what ``tools/lefm_growth.py`` computes from the runs."""
    assert sorted(r["dx"] for r in LG_RUNS if LG.m_of(r) == 3) == [1e-3, 1.5e-3, 2e-3]
    assert [(r["dx"], r["delta"]) for r in LG_RUNS if LG.m_of(r) == 4] == [(1.5e-3, pytest.approx(6e-3))]
    # every plate grew ("not converged" flags ADR's step cap in cycles after a crack had started
    # to run, which the report lists)
    assert all(len(r["rows"]) == 4 and all(math.isfinite(row["ratio"]) for row in r["rows"]) for r in LG_RUNS)
    assert [list(j) for j in LG.judge(LG_RUNS)] == LG_STORED["judged"]


@pytest.mark.parametrize("claim,met,figure", study_targets(LG_STORED["judged"]))
def test_each_lefm_growth_claim_of_the_study(claim, met, figure):
    """Issue 24 item 5 as the committed study measured it: asserted where met, strictly xfailed
    with the figure where not (the growth load does not approach LEFM as dx falls at m = 3)."""
    assert met, f"{claim}: {figure}"


def test_the_growth_extrapolation_recovers_a_line_and_needs_three_resolutions():
    """``extrapolate``: mean = r_inf + c delta / a fitted exactly on runs built from a line, and
    None from two resolutions."""

    def run(dx, a_over_delta):
        delta = 3 * dx
        a = a_over_delta * delta
        return {"dx": dx, "delta": delta, "rows": [{"a": a}], "mean_ratio": 1.2 - 0.3 / a_over_delta}

    rs = [run(2e-3, 3.0), run(1e-3, 6.0), run(1.5e-3, 4.0)]
    r_inf, c = LG.extrapolate(rs)
    assert r_inf == pytest.approx(1.2, abs=1e-12) and c == pytest.approx(-0.3, abs=1e-12)
    assert LG.fit_x(rs) == pytest.approx([1 / 3, 1 / 4, 1 / 6])  # coarsest first
    assert LG.extrapolate(rs[:2]) is None


# measured at this coarse resolution (dx = 1 mm, m = 3, R = 6 delta; docs/verification/kink.md has
# the series): bond-based PD kinks at -60.4 deg, 10.2 deg short of MTS's -70.5 deg (-60.4 deg at
# R = 10 and 13 delta too). The square lattice at m = 3 has no bond direction between 63.4 deg (the
# (1, 2) bonds) and 90 deg, and the path follows a (1, 2) staircase; turned lattices give -49 to
# -63 deg. The band is that deficit plus 2.5 deg (half the aim), not the 5 deg,
# which bond-based PD misses at every resolution run. A straight crack (mode I, or a kink that
# does not happen) is 70 deg off.
KINK_BAND_COARSE = 12.5  # [deg]


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["II", "I"])
def test_crack_in_a_mode_ii_field_kinks_towards_mts(mode):
    """A crack in a pure mode II K field (bond-based PD, tension-only bonds, quasi-static
    event-by-event breaking) kinks within 12.5 deg of MTS's -70.5 deg over its first 1-3
    horizons; the same crack in a mode I field grows straight (within 2 deg of 0), which
    the mode II bound rejects."""
    r = K.kink("bond_based", mode, dx=1e-3, radius=0.018)
    print({k: v for k, v in r.items() if k != "crack_xy"})
    assert r["grown"] and r["angle_deg"] is not None
    if mode == "II":
        assert abs(r["angle_deg"] - K.mts_angle(0.0, 1.0)) <= KINK_BAND_COARSE
    else:
        assert abs(r["angle_deg"]) <= 2.0
        assert abs(r["angle_deg"] - K.mts_angle(0.0, 1.0)) > KINK_BAND_COARSE
