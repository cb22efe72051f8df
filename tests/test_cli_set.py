"""--set of a whole mapping (issue 15: switching a load between a ramp and a step from the
command line), the paper-literal readings of the shipped scenes as one --set each, and the
message when a stale key is left in a mapping that takes none."""

import json
import subprocess
import sys

import pytest
import yaml

from cbpd_taichi import registry, schema


def _scene(name, sets):
    path = registry.resolve(name)
    return schema.validate(schema.apply_overrides(yaml.safe_load(path.read_text()), sets), path)


def test_a_whole_time_mapping_replaces_the_old_one():
    # the beam's impact is a ramp (t1 = 196 us): a step replaces it, the stale t1 goes with it
    sc = _scene("notched_beam", ["boundary.0.time={type: constant}"])
    assert sc["boundary"][0]["time"] == {"type": "constant"}
    # and back: the branching plate's step becomes the paper's Eq. 49 ramp, units converted
    sc = _scene(
        "crack_branching", ["boundary.0.time={type: ramp, t1: 50 us}", "boundary.1.time={type: ramp, t1: 50.0e-6}"]
    )
    assert [bc["time"] for bc in sc["boundary"][:2]] == [{"type": "ramp", "t1": pytest.approx(50e-6)}] * 2


def test_a_stale_key_names_the_fix_not_an_empty_list():
    with pytest.raises(schema.SceneFileError) as e:
        _scene("notched_beam", ["boundary.0.time.type=constant"])  # t1 stays behind
    msg = str(e.value)
    assert "boundary[0].time.t1" in msg and "Allowed here: ." not in msg
    assert "--set 'boundary.0.time={type: constant}'" in msg


@pytest.mark.parametrize(
    "name, sets, key, value",
    [
        ("crack_branching", ["material.critical_energy=paper_eq41"], ("material", "critical_energy"), "paper_eq41"),
        ("notched_beam", ["material.critical_energy=paper_eq41"], ("material", "critical_energy"), "paper_eq41"),
        ("cylinder", ["material.K_Ic=6.0e9"], ("material", "K_Ic"), 6.0e9),
    ],
)
def test_the_paper_literal_readings_are_one_set_away(name, sets, key, value):
    default = _scene(name, [])
    assert default["material"]["critical_energy"] == "corrected"  # G_effective = G_c by default
    sc = _scene(name, sets)
    assert sc[key[0]][key[1]] == value


def test_set_of_a_whole_mapping_from_the_command_line(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "cbpd_taichi",
            "scene",
            "notched_beam",
            "--set",
            "boundary.0.time={type: constant}",
            "--t-end",
            "2e-6",
            "--no-render",
            "--quiet",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["boundary"][0]["time"] == {"type": "constant"}
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"


def test_t_end_of_an_adr_scene_keeps_its_fictitious_step():
    """``--t-end`` (``registry.load(t_end=...)``) on an ADR scene: the scene's fictitious step
    (plate_hole: 1000 s / 1000 steps) is kept and time.adr_steps becomes the steps to the new
    t_end, rounded up; a --set of time.adr_steps wins; an explicit scene's time is untouched."""
    _, sc = registry.load("plate_hole")
    assert (sc["time"]["t_end"], sc["time"]["adr_steps"]) == (1000.0, 1000)
    for t_end, steps in ((5.0, 5), (5.5, 6), (2500.0, 2500)):
        _, sc = registry.load("plate_hole", t_end=t_end)
        assert (sc["time"]["t_end"], sc["time"]["adr_steps"]) == (t_end, steps)
    _, sc = registry.load("plate_hole", ["time.adr_steps=7"], t_end=5.0)
    assert (sc["time"]["t_end"], sc["time"]["adr_steps"]) == (5.0, 7)
    # the step of the scene as the --set overrides leave it: 200 s / 1000 steps
    _, sc = registry.load("plate_hole", ["time.t_end=200.0"], t_end=10.0)
    assert (sc["time"]["t_end"], sc["time"]["adr_steps"]) == (10.0, 50)
    _, sc = registry.load("notched_beam", t_end=1e-4)
    assert sc["time"]["t_end"] == 1e-4 and "adr_steps" not in sc["time"]
