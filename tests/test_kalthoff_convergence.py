"""The Kalthoff-Winkler convergence study (issue 24, item 3; ``tools/kalthoff_convergence.py``,
docs/verification/kalthoff_convergence.md): the figures the report takes from each run's
summary.json against hand-written summaries, the study's runs against what its report claims
they are. The tool's quick mode end to end, where mirror-image notches must give mirror-image
cracks, runs with the other studies' from ``tools/verify.py --studies``
(tests/test_verification.py)."""

import json
from pathlib import Path

import pytest
from helpers import load_tool, study_targets

ROOT = Path(__file__).resolve().parents[1]


KC = load_tool("kalthoff_convergence")


def crack(origin, *, angle=None, kink=None, t_init=None, t_branch=None, nucleated=False, t_nucleated=None):
    angles = [{"window_m": [0.0, 0.005], "angle_deg": 45.0, "n_particles": 9}]
    if angle is not None:
        angles.append({"window_m": [0.005, 0.025], "angle_deg": angle, "n_particles": 51})
    return {
        "origin": list(origin),
        "nucleated": nucleated,
        "t_nucleated": t_nucleated,
        "t_init": t_init,
        "t_branch": t_branch,
        "angle_deg": kink,
        "angles": angles,
    }


def test_a_row_takes_the_notch_cracks_their_window_and_the_far_edge_crack():
    summary = {
        "n_particles": 20000,
        "cracks": [
            # listed upper first: the row must sort them by the notch they start at
            crack((0.05, 0.125), angle=64.0, kink=46.0, t_init=19.4e-6, t_branch=None),
            crack((0.05, 0.075), angle=-62.5, kink=-44.0, t_init=19.6e-6, t_branch=43.0e-6),
            # nucleated: one at the far edge (x > 80 mm), one near the notches (not the far edge)
            crack((0.0995, 0.0955), angle=82.0, nucleated=True, t_nucleated=29.2e-6, t_init=29.2e-6),
            crack((0.06, 0.1), angle=10.0, nucleated=True, t_nucleated=12.0e-6, t_init=12.0e-6),
        ],
        "energy": {"dissipated": 3.0},
        "dissipation_per_crack_length": 1.49,
        "energy_balance_error": 7e-4,
        "thickness": 0.001,
        "dx": 0.001,
        "m": 3,
    }
    r = KC.row("m3_dx1", summary)
    assert r["angle_lower"] == 62.5 and r["angle_upper"] == 64.0
    assert r["angle_mean"] == pytest.approx(63.25) and r["mirror_diff"] == pytest.approx(1.5)
    assert r["kink_mean"] == pytest.approx(45.0)
    assert r["t_crack_init"] == 19.4e-6 and r["t_branch"] == 43.0e-6
    assert r["t_far_edge"] == 29.2e-6  # not the 12 us crack at x = 60 mm
    assert r["dissipated_per_thickness"] == pytest.approx(3000.0)
    # no crack from the far edge, no window angle: None, never a number
    r = KC.row("x", {**summary, "cracks": summary["cracks"][:1]})
    assert r["t_far_edge"] is None and r["angle_lower"] is None and r["mirror_diff"] is None
    assert r["angle_mean"] == 64.0


def _r(label, dx, m, a, b):
    return {
        "label": label,
        "dx": dx,
        "m": m,
        "angle_lower": a,
        "angle_upper": b,
        "angle_mean": (a + b) / 2,
        "mirror_diff": b - a,
    }


def test_judging_uses_the_two_finest_resolutions_and_the_worst_mirror_pair():
    rows = [
        _r("m3_dx1", 1e-3, 3, 62.5, 62.5),
        _r("m3_dx1_q", 1e-3, 3, 60.0, 64.0),
        _r("m3_dx0p5", 5e-4, 3, 66.0, 66.0),
        _r("m3_dx0p4", 4e-4, 3, 68.0, 68.0),
        _r("m6_dx0p5", 5e-4, 6, 70.0, 70.0),
    ]
    (finest, ok1, fig1), (band, ok2, _), (mirror, ok3, fig3), (fine, ok4, fig4) = KC.judge(rows)
    assert "0.5 and 0.4 mm" in finest and ok1 and "2.0 deg apart" in fig1
    assert ok2  # 66 and 68 are within 63-75
    assert not ok3 and "+4.0" in fig3 and "m3_dx1_q" in fig3
    assert "two finest" in fine and ok4 and "+0.0" in fig4  # the 1 mm pair is not among the finest
    rows[3] = _r("m3_dx0p4", 4e-4, 3, 70.0, 70.0)  # 4 deg from the 0.5 mm run
    assert not KC.judge(rows)[0][1]
    s = KC.series(rows)
    assert [p[0]["label"] for p in s["fixed_m"]] == ["m3_dx1", "m3_dx0p5", "m3_dx0p4"]
    assert s["fixed_m"][0][1]["label"] == "m3_dx1_q" and s["fixed_m"][1][1] is None
    assert [r["label"] for r in s["fixed_delta"]] == ["m3_dx1", "m6_dx0p5"]  # delta = 3 mm, by m


def test_the_study_holds_the_runs_its_report_describes():
    """Fixed m = 3 at dx = 1, 0.75, 0.5, 0.4 mm, each also with both notches moved up by dx/4;
    fixed delta = 3 mm at m = 3, 4, 6; the thickness = dx of the base scene everywhere."""
    from cbpd_taichi import sweep

    sw = sweep.load_sweep(KC.SWEEP)
    got = {}
    for r in sw.runs:
        kv = dict(o.split("=", 1) for o in r.overrides)
        dx, m = float(kv["lattice.dx"]), float(kv.get("horizon.m", 3))
        assert float(kv["material.thickness"]) == dx, r.label
        ys = (
            [json.loads(kv[f"geometry.cracks.{k}.{e}"])[1] for k in (0, 1) for e in ("from", "to")]
            if r.label.endswith("_q")
            else [0.075, 0.075, 0.125, 0.125]
        )
        assert ys == pytest.approx([0.075 + dx / 4] * 2 + [0.125 + dx / 4] * 2, abs=1e-12) or not r.label.endswith("_q")
        got[r.label] = (dx, m)
    fixed_m = sorted(dx for lab, (dx, m) in got.items() if m == 3 and not lab.endswith("_q"))
    assert fixed_m == [4e-4, 5e-4, 7.5e-4, 1e-3]
    assert all(lab + "_q" in got for lab, (dx, m) in got.items() if m == 3 and not lab.endswith("_q"))
    assert sorted(m for dx, m in got.values() if abs(dx * m - 3e-3) < 1e-12) == [3, 3, 4, 6]  # m3_dx1 and its _q


REPORT = ROOT / "docs" / "verification" / "kalthoff_convergence.json"
STORED = json.loads(REPORT.read_text()) if REPORT.is_file() else {"rows": [], "judged": []}


def test_the_committed_report_is_the_tools_reading_of_its_runs():
    """docs/verification/kalthoff_convergence.json: the study (not quick mode), every run of both
    sweep files, and the judged claims are what the tool computes from the stored rows (a report
    edited by hand, or written by an older tool, fails)."""
    from cbpd_taichi import sweep

    assert STORED["rows"] and not STORED["quick"]
    labels = [r.label for f in (KC.SWEEP, *(f for f, _ in KC.COMPANIONS)) for r in sweep.load_sweep(f).runs]
    assert [r["label"] for r in STORED["rows"]] == labels
    assert [list(j) for j in KC.judge(STORED["rows"])] == STORED["judged"]


@pytest.mark.parametrize("claim,met,figure", study_targets(STORED["judged"]))
def test_each_target_of_the_study(claim, met, figure):
    """Each target of issue 24 item 3 as the committed study measured it: asserted where met, a
    strict xfail with the measured figure where not (a rerun that meets it then XPASSes, which
    fails, and the report's statement must change with it)."""
    assert met, f"{claim}: {figure}"
