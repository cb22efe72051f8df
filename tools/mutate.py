"""Mutation check: put one-line mistakes into a scratch copy of the repository, one at a time,
and run the quick tests that should catch each (issue 26 item 5).

    python tools/mutate.py                   # the whole list (about 10 min on 2 cores)
    python tools/mutate.py --list            # the mistakes, the tests that should catch them
    python tools/mutate.py --only tension-only-bond-based --only crack-tip-not-cut

A mistake is (name, file, a substring of the one line it changes, what that substring
becomes, the tests that should fail). The working tree is never modified: its files (tracked
and untracked, less what git ignores) are copied to a temporary folder, where each mistake is
written, tested and undone. The tests run as ``python -m pytest -n 0 -x -m "not slow"`` in
that copy (no bytecode written, so no stale .pyc hides a mistake), after a baseline run of
every named test on the unmodified copy: a mistake counts as killed only if the same tests
passed without it.

Results: ``killed`` (a test failed), ``SURVIVED`` (every test passed: a claim without a test
that can fail), ``stale`` (the substring is not on exactly one line of the file: the list has
fallen behind the code), ``error`` (pytest could not run the tests: a collection error, none
selected, or a timeout). The exit status is 1 when a mistake survived or the list is stale.

When code lands, add a mistake for it here (and the quick test that kills it); a survivor is
a missing test, not a reason to drop the mistake.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutation:
    name: str
    what: str  # what the mistake is, in words
    file: str  # relative to the repository root
    old: str  # a substring of exactly one line of the file
    new: str  # what that substring becomes
    tests: tuple[str, ...]  # pytest node ids or files that should catch it


def _m(name, what, file, old, new, *tests):
    return Mutation(name, what, file, old, new, tuple(tests))


F = "tests/test_failure.py"
MUTATIONS = (
    # ---------------------------------------------------------------- the models
    _m(
        "tension-only-cbpd",
        "CBPD ignores tension_only (compressed bonds break)",
        "cbpd_taichi/models/cbpd.py",
        "return self.breaks(self.failure_energy(s, il, q), s, il)",
        "return self.failure_energy(s, il, q) > self.w_c * il",
        f"{F}::test_tension_only_for_every_model[cbpd]",
    ),
    _m(
        "tension-only-bond-based",
        "bond-based PD ignores tension_only",
        "cbpd_taichi/models/bond_based.py",
        "return self.breaks(self.failure_energy(s, il, 0.0), s, il)",
        "return self.failure_energy(s, il, 0.0) > self.w_c * il",
        f"{F}::test_tension_only_for_every_model[bond_based]",
    ),
    _m(
        "tension-only-algorithm1",
        "Algorithm 1 ignores tension_only",
        "cbpd_taichi/models/algorithm1.py",
        "if self.breaks(self.failure_energy(s, il, q_p + q_j), s, il) and",
        "if self.failure_energy(s, il, q_p + q_j) > self.w_c * il and",
        f"{F}::test_tension_only_for_every_model[algorithm1]",
    ),
    _m(
        "tension-only-shared",
        "the models' shared failure test ignores tension_only",
        "cbpd_taichi/models/bonds.py",
        "crit = crit & (s > 0)",
        "crit = crit",
        f"{F}::test_tension_only_for_every_model",
    ),
    _m(
        "k_t-flipped",
        "the bond-pair constant k_t with the wrong sign",
        "cbpd_taichi/models/bonds.py",
        "self.k_t = float(mat.k_t) if self.has_pair else 0.0",
        "self.k_t = -float(mat.k_t) if self.has_pair else 0.0",
        "tests/test_material.py::test_effective_constants_on_patch",
    ),
    _m(
        "w_c-halved",
        "the critical bond energy w_c halved",
        "cbpd_taichi/material.py",
        "self.w_c = 3.0 * self.Gc / (2.0 * h * d**3)",
        "self.w_c = 1.5 * self.Gc / (2.0 * h * d**3)",
        "tests/test_material.py::test_fracture_energy_of_a_straight_crack",
    ),
    _m(
        "bond-based-micromodulus",
        "bond-based c_n from (lambda + 2 mu) instead of (lambda + mu)",
        "cbpd_taichi/models/bond_based.py",
        "return 12.0 * (lam + mu) / (math.pi * mat.thickness * mat.delta**3), 0.0",
        "return 12.0 * (lam + 2 * mu) / (math.pi * mat.thickness * mat.delta**3), 0.0",
        "tests/test_material.py::test_corrected_formulas_closed_form",
    ),
    _m(
        "bond-based-force-halved",
        "the bond-based force half of its energy's gradient",
        "cbpd_taichi/models/bond_based.py",
        "        f *= cn",
        "        f *= 0.5 * cn",
        "tests/test_energy_gate.py::test_dissipated_energy_is_what_the_breaking_bonds_take_out[bond_based]",
    ),
    _m(
        "algorithm1-pair-sign",
        "Algorithm 1 sums the pair rotations with the wrong sign",
        "cbpd_taichi/models/algorithm1.py",
        "g -= bonds.weight(self.s, c) * sgn * dth",
        "g += bonds.weight(self.s, c) * sgn * dth",
        "tests/test_kernels.py::test_o_n_kernel_equals_algorithm1_at_small_strain",
    ),
    _m(
        "half-kick-full",
        "a full kick for the first half kick of velocity Verlet",
        "cbpd_taichi/solver.py",
        "vi = v0 + 0.5 * dt * a0",
        "vi = v0 + dt * a0",
        "tests/test_kernels.py::test_energy_conserved_in_free_vibration",
    ),
    # ---------------------------------------------------------------- failure and its booking
    _m(
        "dissipation-cbpd-stretch",
        "CBPD does not book the stretch energy of a breaking bond as dissipated",
        "cbpd_taichi/models/cbpd.py",
        "e_diss += 0.25 * self.c_n * s * so * w / il",
        "e_diss += 0.0",
        f"{F}::test_overload_breaks_exactly_the_bonds_over_the_criterion_and_books_their_energy",
    ),
    _m(
        "dissipation-cbpd-pair",
        "CBPD does not book the pair energy of a breaking bond as dissipated",
        "cbpd_taichi/models/cbpd.py",
        "e_diss += 0.25 * self.k_t * ((full - new) + (full_o - new_o) - (full_d - new_d))",
        "e_diss += 0.0",
        f"{F}::test_overload_breaks_exactly_the_bonds_over_the_criterion_and_books_their_energy",
    ),
    _m(
        "dissipation-bond-based",
        "bond-based PD does not book a breaking bond's energy as dissipated",
        "cbpd_taichi/models/bond_based.py",
        "e_diss += 0.25 * cn * s * so * w / il",
        "e_diss += 0.0",
        "tests/test_energy_gate.py::test_dissipated_energy_is_what_the_breaking_bonds_take_out[bond_based]",
    ),
    _m(
        "pair-share-in-failure",
        "a bond's failure energy with half its pair terms (eq39's share) by default",
        "cbpd_taichi/models/bonds.py",
        'self.pair_fail = 0.25 if mat.bond_energy == "eq39" else 0.5',
        'self.pair_fail = 0.25 if mat.bond_energy == "eq39" else 0.25',
        f"{F}::test_a_bond_just_below_its_critical_energy_holds_and_just_above_breaks",
    ),
    _m(
        "no-fail-one-end",
        "a bond is unbreakable only when its first end is in a no-fail region",
        "cbpd_taichi/solver.py",
        "unbreakable = s.nofail[f.rows()] | s.nofail[f.col]",
        "unbreakable = s.nofail[f.rows()]",
        f"{F}::test_no_fail_region_keeps_every_bond_with_an_end_in_it",
    ),
    # ---------------------------------------------------------------- loads and regions
    _m(
        "region-one-layer-too-many",
        "a rectangular region reaches 1 mm past its limits (one layer too many)",
        "cbpd_taichi/specimen.py",
        "return lat.Rectangle(x0 - tx, x1 + tx, y0 - ty, y1 + ty)",
        "return lat.Rectangle(x0 - tx - 1e-3, x1 + tx + 1e-3, y0 - ty - 1e-3, y1 + ty + 1e-3)",
        "tests/test_regions.py",
    ),
    _m(
        "region-open",
        "a region without its boundary (the rows on its limits left out)",
        "cbpd_taichi/specimen.py",
        "sel = make_shape(region, key, inclusive=True).contains(spec.x)",
        "sel = make_shape(region, key, inclusive=False).contains(spec.x)",
        "tests/test_regions.py",
    ),
    _m(
        "velocity-components",
        "a velocity condition prescribes both components whatever its components",
        "cbpd_taichi/specimen.py",
        "spec.vmask[sel] = mask",
        "spec.vmask[sel] = 1.0",
        "tests/test_regions.py",
    ),
    _m(
        "traction-edge-length",
        "a traction's edge length without the last spacing",
        "cbpd_taichi/specimen.py",
        "length = float(np.ptp(along)) + spec.dx",
        "length = float(np.ptp(along))",
        "tests/test_loads.py::test_traction_total_force_is_value_times_edge_length_times_thickness",
    ),
    _m(
        "ramp-slope",
        "the ramp time function rises at half its rate",
        "cbpd_taichi/loads.py",
        "f = ti.min(t / p[0], 1.0)",
        "f = ti.min(0.5 * t / p[0], 1.0)",
        "tests/test_loads.py::test_time_functions_in_the_kernels",
    ),
    _m(
        "pressure-inward",
        "a pressure pulls instead of pushes",
        "cbpd_taichi/loads.py",
        "b += self.brad[i] * f * d / ti.max(d.norm(), 1e-30)",
        "b -= self.brad[i] * f * d / ti.max(d.norm(), 1e-30)",
        "tests/test_loads.py::test_pressure_total_radial_force_is_value_times_mean_circumference",
    ),
    _m(
        "initial-velocity-halved",
        "half the initial velocity",
        "cbpd_taichi/specimen.py",
        'spec.v0[sel] = np.asarray(ic["value"], float)',
        'spec.v0[sel] = 0.5 * np.asarray(ic["value"], float)',
        "tests/test_initial.py::test_a_free_plate_moves_rigidly_with_its_kinetic_energy",
    ),
    # ---------------------------------------------------------------- pre-cracks
    _m(
        "crack-tip-not-cut",
        "a pre-crack does not cut a bond its tip touches",
        "cbpd_taichi/lattice.py",
        "(d3 * d4 <= 0)",
        "(d3 * d4 < 0)",
        "tests/test_precracks.py",
    ),
    _m(
        "crack-line-end-not-cut",
        "a pre-crack does not cut a bond with one end on the crack line",
        "cbpd_taichi/lattice.py",
        "(d1 * d2 <= 0)",
        "(d1 * d2 < 0)",
        "tests/test_precracks.py",
    ),
    _m(
        "crack-one-layer-past-tip",
        "a pre-crack cuts one spacing past its tip",
        "cbpd_taichi/lattice.py",
        "cut |= segments_cross(pi, pj, p0, p1)",
        "cut |= segments_cross(pi, pj, p0, np.add(p1, np.subtract(p1, p0) / np.hypot(*np.subtract(p1, p0))"
        " * np.min(np.hypot(*(pj - pi).T))))",
        "tests/test_precracks.py",
    ),
    # ---------------------------------------------------------------- the crack analysis
    _m(
        "crack-speed-doubled",
        "the crack speed twice the slope of length over time",
        "cbpd_taichi/analysis.py",
        "return float(np.linalg.lstsq(A, LL, rcond=None)[0][0])",
        "return 2.0 * float(np.linalg.lstsq(A, LL, rcond=None)[0][0])",
        "tests/test_analysis.py::test_tip_and_speed_of_a_crack_running_at_known_speed",
    ),
    _m(
        "crack-length-straight",
        "the crack length as the straight distance from the origin, not along the path",
        "cbpd_taichi/analysis.py",
        "return dijkstra(self._crack_graph(c), directed=False, indices=k)[:k]",
        "return np.linalg.norm(self.x[c.members] - c.origin, axis=1)",
        "tests/test_analysis.py::test_length_follows_the_path_of_an_l_shaped_and_a_curved_crack",
    ),
    _m(
        "window-edge-tie",
        "an angle window's edges without a rounding tolerance (mirror-image cracks select different points)",
        "cbpd_taichi/analysis.py",
        "sel = (r >= r0 - tol) & (r <= r1 + tol)",
        "sel = (r >= r0) & (r <= r1)",
        "tests/test_analysis.py::test_mirror_image_cracks_give_mirror_image_figures",
    ),
    _m(
        "face-row-tie",
        "a row exactly delta from a pre-crack line counted as a face row by rounding",
        "cbpd_taichi/analysis.py",
        "(s < -delta - tol) & (s >= -L - tol) & (q < delta - tol)",
        "(s < -delta) & (s >= -L) & (q < delta)",
        "tests/test_analysis.py::test_mirror_image_cracks_give_mirror_image_figures",
    ),
    _m(
        "rayleigh-kappa",
        "the Rayleigh equation with mu / (lambda + mu)",
        "cbpd_taichi/analysis.py",
        "kappa = mu / (lam + 2 * mu)",
        "kappa = mu / (lam + mu)",
        "tests/test_analysis.py::test_rayleigh_speed_against_known_values",
    ),
    # ---------------------------------------------------------------- input
    _m(
        "yaml-duplicate-keys",
        "a scene key given twice keeps the last value silently",
        "cbpd_taichi/schema.py",
        "raw = strict_load(text)",
        "raw = yaml.safe_load(text)",
        "tests/test_input.py::test_a_key_twice_is_refused_naming_the_key_and_both_lines",
    ),
    # ---------------------------------------------------------------- contact and impactors
    _m(
        "contact-force-sign",
        "the contact force attracts instead of repelling",
        "cbpd_taichi/forces/contact.py",
        "                        f += fn * e",
        "                        f -= fn * e",
        "tests/test_contact.py::test_contact_force_is_its_formula",
    ),
    _m(
        "contact-intact-bond-touches",
        "pairs joined by an intact bond also repel",
        "cbpd_taichi/forces/contact.py",
        "touch = (sv.state.bond[b] & 1) == 0  # the bond is broken: the pair may touch",
        "touch = True  # the bond is broken: the pair may touch",
        "tests/test_contact.py::test_contact_force_is_its_formula",
    ),
    _m(
        "contact-candidates-unsorted",
        "the candidate list not sorted (the force sum's order then depends on when the list was built)",
        "cbpd_taichi/forces/contact.py",
        "while pos > 0 and self.cand[i, pos - 1] > j:",
        "while pos < 0 and self.cand[i, pos - 1] > j:",
        "tests/test_contact.py::test_candidates_are_the_brute_force_pairs",
    ),
    _m(
        "contact-energy-not-booked",
        "the contact potential left out of the energy balance",
        "cbpd_taichi/forces/contact.py",
        "out[0] += 0.25 * self.c_c * sv.ref.vol[i] * sv.ref.vol[j] * (self.d_c - r) ** 2",
        "out[0] += 0.0 * self.c_c * sv.ref.vol[i] * sv.ref.vol[j] * (self.d_c - r) ** 2",
        "tests/test_contact.py::test_collision_closes_the_energy_balance",
    ),
    _m(
        "friction-not-booked",
        "friction's work not booked as dissipation",
        "cbpd_taichi/forces/contact.py",
        "self.fdiss[i] -= 0.5 * dt",
        "self.fdiss[i] -= 0.0 * dt",
        "tests/test_contact.py::test_friction_is_booked",
    ),
    _m(
        "impactor-reaction-halved",
        "the impactor feels half the reaction (momentum not conserved)",
        "cbpd_taichi/forces/impactors.py",
        "self.react[q, p] = -fq * sv.ref.vol[p]",
        "self.react[q, p] = -0.5 * fq * sv.ref.vol[p]",
        "tests/test_contact.py::test_rigid_impactor_momentum_and_energy",
    ),
    _m(
        "impactor-work-not-booked",
        "a prescribed impactor's work not booked as external work",
        "cbpd_taichi/forces/impactors.py",
        "self.work -= 0.5 * dt * float((self.F[q] + F[q]) @ self.Vh[q])",
        "self.work -= 0.0 * dt * float((self.F[q] + F[q]) @ self.Vh[q])",
        "tests/test_contact.py::test_prescribed_impactor_books_its_work",
    ),
    _m(
        "impactor-initial-ke-not-booked",
        "a free impactor's initial kinetic energy not booked as external work",
        "cbpd_taichi/forces/impactors.py",
        "self.work = float(np.sum(0.5 * self.M * self.free * (self.V**2).sum(axis=1)))",
        "self.work = 0.0",
        "tests/test_contact.py::test_rigid_impactor_momentum_and_energy",
    ),
    _m(
        "contact-step-not-shortened",
        "the stable time step ignores the contact stiffness",
        "cbpd_taichi/forces/contact.py",
        "return math.sqrt(2 * material.rho / (total + 2 * alpha * bond_sum(material)))",
        "return math.sqrt(2 * material.rho / total)",
        "tests/test_contact.py::test_contact_constant_is_the_share_of_the_bond_sum",
    ),
    # ---------------------------------------------------------------- events and the viewer
    _m(
        "cut-energy-not-dissipated",
        "the scalpel's bonds break without booking their energy",
        "cbpd_taichi/events.py",
        "solver.state.diss.from_numpy(diss + (before - after))",
        "solver.state.diss.from_numpy(diss)",
        "tests/test_interactive.py::test_scalpel_breaks_exactly_the_bonds_across_it_and_books_them",
    ),
    _m(
        "cut-open-segment",
        "the scalpel breaks no bond",
        "cbpd_taichi/events.py",
        "return (state == 1) & lat.crack_cut_mask(x, fam, [(tuple(p0), tuple(p1))])",
        "return (state == 1) & lat.crack_cut_mask(x, fam, [(tuple(p0), tuple(p1))]) & (state == 2)",
        "tests/test_interactive.py::test_scalpel_breaks_exactly_the_bonds_across_it_and_books_them",
    ),
    _m(
        "kick-work-not-booked",
        "the hammer's kick not booked as external work",
        "cbpd_taichi/events.py",
        "solver.state.work.from_numpy(work + np.where(sel, gain, 0.0))",
        "solver.state.work.from_numpy(work)",
        "tests/test_interactive.py::test_hammer_kick_energy_is_the_booked_work",
    ),
    _m(
        "event-one-step-late",
        "a saved session's events replay one step late",
        "cbpd_taichi/interactive.py",
        'e = {**_plain(event), "step": int(s.n_steps)}',
        'e = {**_plain(event), "step": int(s.n_steps) + 1}',
        "tests/test_interactive.py::test_saved_session_replays_bitwise",
    ),
)


def by_name() -> dict[str, Mutation]:
    return {m.name: m for m in MUTATIONS}


def apply(text: str, m: Mutation) -> str | None:
    """``text`` with the mistake put in, or None when ``m.old`` is not on exactly one line
    (or is more than once on it)."""
    lines = text.splitlines(keepends=True)
    hits = [k for k, line in enumerate(lines) if m.old in line]
    if len(hits) != 1 or lines[hits[0]].count(m.old) != 1:
        return None
    k = hits[0]
    lines[k] = lines[k].replace(m.old, m.new)
    return "".join(lines)


def scratch_copy(root: Path = ROOT) -> Path:
    """A copy of the working tree (tracked and untracked files, less what git ignores) in a
    new temporary folder."""
    dst = Path(tempfile.mkdtemp(prefix="cbpd-mutate-"))
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=root,
            capture_output=True,
            check=True,
        ).stdout
        files = [f for f in out.decode().split("\0") if f]
    except (OSError, subprocess.CalledProcessError):
        files = None
    if files is None:  # not a git checkout: everything but caches and run folders
        shutil.rmtree(dst)
        shutil.copytree(
            root, dst, ignore=shutil.ignore_patterns(".git", "__pycache__", "*.pyc", ".pytest_cache", "runs")
        )
        return dst
    for f in files:
        src = root / f
        if src.is_file():
            (dst / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / f)
    return dst


def run_tests(copy: Path, tests, timeout: float):
    """(returncode, seconds, output) of the quick tests ``tests`` in ``copy``."""
    env = {**os.environ, "PYTHONPATH": str(copy), "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-m", "pytest", "-n", "0", "-x", "-q", "-m", "not slow", "-p", "no:cacheprovider"]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd + list(tests), cwd=copy, env=env, capture_output=True, text=True, timeout=timeout)
        return r.returncode, time.perf_counter() - t0, r.stdout + r.stderr
    except subprocess.TimeoutExpired as e:
        out = (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        return None, time.perf_counter() - t0, out


def first_failure(output: str) -> str:
    """The node id of the first failing (or erroring) test in pytest's short summary."""
    m = re.search(r"^(?:FAILED|ERROR) (.+?)(?: - .*)?$", output, re.M)
    return m.group(1) if m else ""


def check(m: Mutation, copy: Path, timeout: float) -> dict:
    """Put ``m`` into ``copy``, run its tests, undo it: a row of the table."""
    path = copy / m.file
    original = path.read_text(encoding="utf-8")
    mutated = apply(original, m)
    if mutated is None:
        return {"name": m.name, "result": "stale", "seconds": 0.0, "by": f"{m.old!r} not on one line of {m.file}"}
    path.write_text(mutated, encoding="utf-8")
    try:
        rc, secs, out = run_tests(copy, m.tests, timeout)
    finally:
        path.write_text(original, encoding="utf-8")
    if rc == 1:
        return {"name": m.name, "result": "killed", "seconds": secs, "by": first_failure(out)}
    if rc == 0:
        return {"name": m.name, "result": "SURVIVED", "seconds": secs, "by": ""}
    why = "timeout" if rc is None else f"pytest exit {rc}" + (" (no test selected)" if rc == 5 else "")
    return {"name": m.name, "result": "error", "seconds": secs, "by": why + ": " + out.strip()[-300:]}


def table(rows) -> str:
    w = max([len(r["name"]) for r in rows] + [8])
    lines = [f"{'mistake':<{w}}  {'result':<8}  {'s':>5}  caught by", f"{'-' * w}  --------  -----  ---------"]
    for r in rows:
        by = r["by"].replace("\n", " ")
        lines.append(f"{r['name']:<{w}}  {r['result']:<8}  {r['seconds']:5.0f}  {by}")
    n = {k: sum(r["result"] == k for r in rows) for k in ("killed", "SURVIVED", "stale", "error")}
    lines.append(
        f"{n['killed']} killed, {n['SURVIVED']} survived, {n['stale']} stale, {n['error']} error(s) "
        f"of {len(rows)} in {sum(r['seconds'] for r in rows):.0f} s"
    )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--list", action="store_true", help="list the mistakes and the tests that should catch them")
    ap.add_argument("--only", action="append", metavar="NAME", help="only this mistake (repeatable)")
    ap.add_argument("--no-baseline", action="store_true", help="skip the run of the tests on the unmodified copy")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per mistake (default 600)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch copy (its path is printed)")
    a = ap.parse_args(argv)
    chosen = list(MUTATIONS)
    if a.only:
        names = by_name()
        unknown = [n for n in a.only if n not in names]
        if unknown:
            print(f"error: unknown mistake(s) {', '.join(unknown)}; --list shows the names", file=sys.stderr)
            return 2
        chosen = [names[n] for n in a.only]
    if a.list:
        for m in chosen:
            print(f"{m.name}: {m.what}\n    {m.file}: {m.old!r} -> {m.new!r}\n    tests: {' '.join(m.tests)}")
        return 0
    copy = scratch_copy()
    print(f"scratch copy: {copy}", flush=True)
    try:
        if not a.no_baseline:
            tests = sorted({t for m in chosen for t in m.tests})
            rc, secs, out = run_tests(copy, tests, a.timeout * 2)
            if rc != 0:
                print(f"baseline: the tests fail without any mistake (exit {rc}, {secs:.0f} s):", file=sys.stderr)
                print(out[-3000:], file=sys.stderr)
                return 2
            print(f"baseline: {len(tests)} test ids pass unmodified ({secs:.0f} s)", flush=True)
        rows = []
        for m in chosen:
            rows.append(check(m, copy, a.timeout))
            r = rows[-1]
            print(f"  {m.name}: {r['result']} ({r['seconds']:.0f} s) {r['by'][:120]}", flush=True)
        print()
        print(table(rows))
        return 1 if any(r["result"] in ("SURVIVED", "stale") for r in rows) else 0
    finally:
        if a.keep:
            print(f"kept: {copy}")
        else:
            shutil.rmtree(copy, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
