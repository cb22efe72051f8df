"""The energy balance as the run's health signal (README "Long runs", scenes/README.md
"Energy balance"): the external work of prescribed velocities is booked so that a smooth
elastic run closes its balance, and a completed run whose balance error exceeds
analysis.energy_tolerance ends with status energy_error and exit status 3."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import scene

from cbpd_taichi.run import balance_error
from cbpd_taichi.simulation import choose_dt
from cbpd_taichi.solver import Solver
from cbpd_taichi.specimen import build_specimen

DATA = Path(__file__).parent / "data"


def cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "cbpd_taichi", *map(str, args)], capture_output=True, text=True, timeout=300
    )


def _max_balance_error(time_fn, safety):
    sc = scene(geometry__shapes=[{"type": "rectangle", "x": [0, 0.02], "y": [0, 0.01]}])
    sc["boundary"] = [
        {
            "type": "velocity",
            "region": {"type": "rectangle", "y": [0.0095, None]},
            "components": ["y"],
            "value": 2.0,
            "time": time_fn,
        },
        {
            "type": "velocity",
            "region": {"type": "rectangle", "y": [None, 0.0005]},
            "components": ["y"],
            "value": -2.0,
            "time": time_fn,
        },
    ]
    spec = build_specimen(sc)
    dt, _ = choose_dt(spec, {"safety": safety})
    s = Solver(spec, dt)
    n = int(round(4e-6 / dt)) // 8
    worst = 0.0
    for _ in range(8):
        s.step(n, fail=False)
        e = s.energies()
        assert e["dissipated"] == 0 and e["broken_bonds"] == 0
        worst = max(worst, balance_error(e))
    assert e["external_work"] > 0 and e["strain"] > 0.1 * e["external_work"]
    return worst


@pytest.mark.parametrize("time_fn", [{"type": "ramp", "t1": 2e-6}, {"type": "linear", "t1": 4e-6}])
def test_work_of_prescribed_velocities_closes_the_balance_to_second_order(time_fn):
    """An uncracked plate pulled apart by prescribed velocities (no failure): the balance
    error kinetic + strain - external work is velocity Verlet's, second order in dt
    (measured 0.81 % / 0.20 % at 0.8 / 0.4 x the stable step, a transient that decays).
    Booking the constraint impulse at the end-of-step velocity instead of the drift velocity
    (the previous code) adds a first-order error: 3 % on the tiny test scene."""
    e1 = _max_balance_error(time_fn, 0.8)
    e2 = _max_balance_error(time_fn, 0.4)
    assert e2 <= 0.0025
    assert 3.0 < e1 / e2 < 5.0  # halving dt quarters it


def test_work_of_an_impact_is_the_kinetic_energy_it_gives():
    """An edge set moving at 30 m/s at t = 0 (a velocity step, as the edge-impact scene):
    the work booked is the kinetic energy the constraint gives plus the work against the
    plate, so the balance closes to Verlet's accuracy: a start-up error from the
    impulsive start that decays, measured 1.1 % after 2 steps, 0.11-0.14 % after 20-30
    (booking the impulse times the new velocity books the jump's energy twice)."""
    sc = scene(geometry__shapes=[{"type": "rectangle", "x": [0, 0.02], "y": [0, 0.01]}])
    sc["boundary"] = [
        {"type": "velocity", "region": {"type": "rectangle", "x": [None, 0.0011]}, "components": ["x"], "value": 30.0}
    ]
    spec = build_specimen(sc)
    dt, _ = choose_dt(spec, {"safety": 0.8})
    s = Solver(spec, dt)
    s.step(20, fail=False)
    for _ in range(5):
        s.step(2, fail=False)
        e = s.energies()
        assert e["external_work"] > 0 and balance_error(e) <= 0.003


@pytest.mark.parametrize("model", ["cbpd", "bond_based"])
def test_dissipated_energy_is_what_the_breaking_bonds_take_out(model):
    """A plate shattering under a random initial velocity field: most bonds break within
    the first steps, while the stored energy is still growing from zero. Booking what a
    breaking bond takes out of the mechanical energy (its energy at the start of the step
    plus the work of its force in the first half kick) closes the balance to 2e-6 of the
    energy (measured); the mean of the start and end energies (the previous booking) books
    energy that never was stored: 10 % of it (cbpd) here."""
    over = {} if model == "cbpd" else {"material__model": "bond_based", "material__nu": 0.25}
    spec = build_specimen(
        scene(geometry__shapes=[{"type": "rectangle", "x": [0, 0.02], "y": [0, 0.02]}], material__G_c=2.0, **over)
    )
    s = Solver(spec, 0.5 * spec.material.stable_dt())
    s.set_velocity(20.0 * np.random.default_rng(7).standard_normal((spec.n, 2)))
    s.compute_forces()
    e0 = s.energies()
    s.step(500)
    e = s.energies()
    assert e["broken_bonds"] > 0.9 * spec.family.n_bonds / 2 and e["dissipated"] > 0
    total0 = e0["kinetic"] + e0["strain"]
    assert abs(e["kinetic"] + e["strain"] + e["dissipated"] - total0) <= 1e-5 * total0


def _write(tmp_path, name, **edits):
    raw = yaml.safe_load((DATA / "tiny.yaml").read_text())
    for path, val in edits.items():
        d = raw
        keys = path.split(".")
        for k in keys[:-1]:
            d = d.setdefault(k, {})
        d[keys[-1]] = val
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(raw))
    return p


def test_a_run_beyond_the_energy_tolerance_ends_with_energy_error(tmp_path):
    """The tiny scene closes its balance within the default 2 % (status ok, exit 0); with a
    tolerance below its measured error the same run ends energy_error, exit 3, with its
    figures and a message in summary.json, and frames/states still written."""
    ok = cli("scene", DATA / "tiny.yaml", "--out", tmp_path / "ok", "--no-render", "--quiet")
    assert ok.returncode == 0, ok.stderr
    s = json.loads((tmp_path / "ok" / "summary.json").read_text())
    assert s["status"] == "ok" and s["energy_tolerance"] == 0.02
    err = s["energy_balance_error"]
    assert 0 < err < 0.02
    tight = _write(tmp_path, "tight", **{"analysis.energy_tolerance": 0.5 * err})
    r = cli("scene", tight, "--out", tmp_path / "bad", "--no-render", "--quiet")
    assert r.returncode == 3
    b = json.loads((tmp_path / "bad" / "summary.json").read_text())
    assert b["status"] == "energy_error"
    assert b["energy_balance_error"] == pytest.approx(err, rel=1e-9)  # the same run
    assert "energy_tolerance" in b["message"] and "Likely causes" in b["message"]
    assert "energy balance does not close" in r.stderr
    assert b["n_fragments"] is not None and "checkpoint" not in b
    assert any((tmp_path / "bad" / "states").iterdir())


def test_rotation_form_above_nu_quarter_cannot_end_ok(tmp_path):
    """The tiny notched plate at nu = 0.3 with the paper's rotation form (k_t < 0) breaks
    bonds with negative energy on damaged families: it cannot end ok (measured: energy_error,
    9 %, the message naming the rotation form); with pair_term auto it does."""
    rot = _write(tmp_path, "rot", **{"material.nu": 0.3, "material.pair_term": "rotation"})
    r = cli("scene", rot, "--out", tmp_path / "rot", "--no-render", "--quiet")
    s = json.loads((tmp_path / "rot" / "summary.json").read_text())
    assert r.returncode == 3 and s["status"] in ("energy_error", "diverged")
    if s["status"] == "energy_error":
        assert "pair_term: auto" in s["message"]
    auto = _write(tmp_path, "auto", **{"material.nu": 0.3})
    r = cli("scene", auto, "--out", tmp_path / "auto", "--no-render", "--quiet")
    s = json.loads((tmp_path / "auto" / "summary.json").read_text())
    assert r.returncode == 0 and s["status"] == "ok", s.get("message")
    assert s["broken_bond_fraction"] > 0 and s["energy"]["dissipated"] > 0
    assert np.isfinite(s["energy_balance_error"])
