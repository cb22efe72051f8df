"""The reproduction report's readings studies and benchmarks (tools/paper/report.py, issue 12):
the shipped sweep files load, each readings study names a default run that is the shipped scene
and a paper-literal run that differs by the paper's formulas, and the side-by-side table, the
crack-angle quantity and the `within` trend give the numbers they are built from."""

from pathlib import Path
from types import SimpleNamespace

import pytest

from cbpd_taichi.sweep import load_sweep
from tools.paper import report


def test_every_study_of_the_report_loads_in_both_modes():
    for f in report.study_files():
        assert f.is_file(), f
        for quick in (False, True):
            sw = load_sweep(f, quick=quick)
            assert sw.runs and sw.report.get("title")
            d = sw.report.get("default")
            assert d is None or d in {r.label for r in sw.runs}
            lit = sw.report.get("paper_literal")
            assert lit is None or lit in {r.label for r in sw.runs}
    assert set(report.BENCHMARKS) <= set(report.STUDIES)


@pytest.mark.parametrize(
    "name, literal",
    [
        (
            "crack_branching_readings",
            {
                "material.critical_energy=paper_eq41",
                "boundary.0.time={type: ramp, t1: 50.0e-6}",
                "boundary.1.time={type: ramp, t1: 50.0e-6}",
            },
        ),
        ("notched_beam_readings", {"material.critical_energy=paper_eq41", "time.t_end=540.0e-6"}),
        ("cylinder_readings", {"material.K_Ic=6.0e9"}),
    ],
)
def test_readings_default_is_the_scene_and_paper_literal_the_printed_formulas(name, literal):
    sw = load_sweep(report.sweeps_dir() / f"{name}.yaml")
    by = {r.label: r for r in sw.runs}
    assert by[sw.report["default"]].set == []  # the shipped scene, nothing overridden
    assert set(by[sw.report["paper_literal"]].set) == literal


def test_crack_angle_is_the_mean_absolute_angle_of_the_cracks():
    s = {"cracks": [{"angle_deg": -42.0}, {"angle_deg": 44.0}, {"angle_deg": None}]}
    assert report.crack_angle(s) == pytest.approx(43.0)
    assert report.crack_angle({"cracks": []}) is None and report.crack_angle({}) is None


def test_within_trend():
    assert report.check_trend("within", [0.068, 0.072], value=(0.06, 0.08))
    assert not report.check_trend("within", [0.068, 0.085], value=(0.06, 0.08))
    t = {"claim": "x", "quantity": "branch_x", "runs": ["a", "b"], "expect": "within", "low": 0.06, "high": 0.08}
    st = _study({"a": {"branch_x": 0.068}, "b": {"branch_x": 0.072}}, {})
    assert report.evaluate_trend(t, st)["status"] == "reproduced"


def _study(values, rep, paper=None):
    runs = [
        report.RunResult(
            label=k,
            status="ok",
            row={"energy_balance_error": 0.001},
            run_dir=Path("."),
            reference={},
            note="",
            values=dict(v),
            paper=dict((paper or {}).get(k, {})),
        )
        for k, v in values.items()
    ]
    return report.Study(name="s", title="S", sweep=SimpleNamespace(report=rep, runs=runs), dir=Path("."), runs=runs)


def test_readings_table_puts_default_and_paper_literal_first_with_ratios():
    vals = {"other": {"t_crack_init": 11e-6}, "paper": {"t_crack_init": 33e-6}, "default": {"t_crack_init": 18e-6}}
    st = _study(
        vals,
        {"default": "default", "paper_literal": "paper"},
        paper={k: {"t_crack_init": 18e-6} for k in ("other", "paper", "default")},
    )
    text = report._readings_table(st)
    head = text.splitlines()[0]
    assert head.index("`default` (default)") < head.index("`paper` (paper-literal)") < head.index("`other`")
    row = next(line for line in text.splitlines() if line.startswith("| crack initiation time"))
    assert "| 18.0 us | 18.0 us (1.00) | 33.0 us (1.83) | 11.0 us (0.61) |" in row
    assert "energy balance error" in text and "0.100 %" in text
    # only the default run is judged
    assert report.variants(st) == {"other", "paper"}
    st.sweep.report["judge_all"] = True
    assert report.variants(st) == set()


def test_identical_runs_of_several_studies_run_once_and_are_copied(tmp_path):
    """Two tiny studies sharing one simulation (as the readings studies share the paper studies'
    base cases): it runs once, the second study gets a copy, and both tables list all runs."""
    import json

    import yaml

    from cbpd_taichi.sweep import read_csv

    tiny = Path(__file__).parent / "data" / "tiny.yaml"

    def sweep(name, runs):
        p = tmp_path / f"{name}.yaml"
        p.write_text(
            yaml.safe_dump(
                {
                    "name": name,
                    "scene": str(tiny),
                    "base": ["output.frames=1"],
                    "runs": [{"label": lab, "set": sets} for lab, sets in runs],
                }
            )
        )
        return load_sweep(p)

    a = sweep("a", [("soft", ["material.E=20e9"]), ("stiff", ["material.E=40e9"])])
    b = sweep("b", [("same", ["material.E=20.0e9", "time.t_end=6.0e-6"]), ("other", ["material.E=30e9"])])
    assert report._config_key(a, a.runs[0]) == report._config_key(b, b.runs[0])
    assert report._config_key(a, a.runs[0]) != report._config_key(b, b.runs[1])
    items = [(a, tmp_path / "out" / "a"), (b, tmp_path / "out" / "b")]
    report.run_deduplicated(items, workers=1, quiet=True)
    sa, sb = (json.loads((tmp_path / "out" / d / "summary.json").read_text()) for d in ("a/soft", "b/same"))
    assert sb == sa and sa["status"] == "ok"  # a copy, not a second run
    rows = read_csv(tmp_path / "out" / "b" / "sweep.csv")
    assert [r["label"] for r in rows] == ["same", "other"] and all(r["status"] == "ok" for r in rows)
    assert rows[0]["t_crack_init"] == sa["t_crack_init"]
    rec = yaml.safe_load((tmp_path / "out" / "b" / "sweep.yaml").read_text())
    assert [r["label"] for r in rec["runs"]] == ["same", "other"]
    assert report._reusable(b, tmp_path / "out" / "b")  # a second reproduction reuses it
