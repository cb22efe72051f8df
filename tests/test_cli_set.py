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
