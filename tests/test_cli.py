"""End to end through the command line (subprocesses, as a user runs it)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from cbpd_taichi import registry

DATA = Path(__file__).parent / "data"
SUMMARY_KEYS = {
    "scene",
    "status",
    "n_particles",
    "n_bonds",
    "dt",
    "n_steps",
    "t_end",
    "wall_time_s",
    "t_crack_init",
    "crack_speed_max",
    "t_branch",
    "n_fragments",
    "broken_bond_fraction",
    "energy",
    "energy_balance_error",
    "versions",
}


def cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "cbpd_taichi", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=600
    )


def test_list_shows_the_paper_scenes():
    r = cli("list")
    assert r.returncode == 0
    for name in ("notched_beam", "crack_branching", "cylinder", "plate_hole"):
        assert name in r.stdout


def test_scenes_are_found_from_any_directory(tmp_path):
    r = cli("list", cwd=tmp_path)
    assert r.returncode == 0 and "notched_beam" in r.stdout
    assert registry.scenes_dir().joinpath("notched_beam.yaml").is_file()


def test_a_source_tree_uses_its_own_scenes(tmp_path, monkeypatch):
    """Code and scenes from one tree: a package next to a pyproject.toml (a checkout, a git
    worktree on PYTHONPATH beside an installed copy) reads that tree's scenes/; elsewhere the
    installed package data (stood in for by a folder of its own here)."""
    import importlib.resources

    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "mine.yaml").write_text("name: mine\n")
    installed = tmp_path / "site" / "scenes"
    installed.mkdir(parents=True)
    (installed / "theirs.yaml").write_text("name: theirs\n")
    (tmp_path / "cbpd_taichi").mkdir()
    monkeypatch.setattr(registry, "__file__", str(tmp_path / "cbpd_taichi" / "registry.py"))
    monkeypatch.setattr(importlib.resources, "files", lambda name: installed)
    assert list(registry.available()) == ["theirs"]  # no pyproject.toml: not a checkout
    (tmp_path / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    assert registry.scenes_dir().resolve() == (tmp_path / "scenes").resolve()
    assert list(registry.available()) == ["mine"]


def test_unknown_scene_lists_choices(tmp_path):
    r = cli("scene", "notched_bem", "--out", tmp_path / "run")
    assert r.returncode == 2
    assert "did you mean 'notched_beam'" in r.stderr and "crack_branching" in r.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(registry.available()))
def test_every_registered_scene_runs_a_few_steps(name, tmp_path):
    path = registry.available()[name]
    raw = yaml.safe_load(path.read_text())
    # explicit: 2 us, at least 6 steps of every scene (the energy gate judges the run: from an
    # impulsive load, as the cylinder's pressure, velocity Verlet's start-up energy error is
    # 4 % after 2 steps, 0.7 % after 6)
    # ADR: --t-end at 5 of the scene's own fictitious steps gives 5 load steps (registry.load
    # keeps the step: replacing t_end alone once shrank it, and the relaxation then ran to its
    # 20-fold step cap, 20,000 steps, 2-4 min), and 5 relaxing
    adr = raw["time"].get("solver") == "adr"
    few = 5 * raw["time"]["t_end"] / raw["time"]["adr_steps"] if adr else 2e-6
    out = tmp_path / "run"
    more = ["--set", "time.adr_max_steps=10"] if adr else []
    r = cli("scene", name, "--t-end", few, *more, "--no-render", "--quiet", "--out", out)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(s)
    assert s["status"] == "ok" and s["n_steps"] >= 1
    assert not adr or (s["adr_load_steps"], s["n_steps"]) == (5, 10)  # a few steps, not the cap
    assert all(np.isfinite(v) for v in s["energy"].values())
    hist = (out / "history.csv").read_text().splitlines()
    assert hist[0].startswith("t [s],kinetic [J],strain [J],external_work [J],dissipated [J],broken_bonds")
    assert len(hist) >= 2
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["name"] == name and cfg["time"]["t_end"] == pytest.approx(few)


def test_run_folder_frames_gif_and_rerender(tmp_path):
    import imageio.v3 as iio

    out = tmp_path / "run"
    r = cli("scene", DATA / "tiny.yaml", "--out", out, "--renderer", "raster", "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok" and s["broken_bond_fraction"] > 0  # broken by the run (pre-cut bonds excluded)
    frames = sorted((out / "frames").glob("damage_*.png"))
    assert len(frames) == 3  # output.frames: 3, t = 0 and t_end included
    gif = iio.imread(out / "tiny.gif", index=None)
    assert gif.shape[0] == 3
    assert (out / "tiny_uy.gif").exists()
    # re-render the saved states: the last frame is reproduced exactly
    r2 = cli("render", out, "--renderer", "raster", "--quiet")
    assert r2.returncode == 0, r2.stderr
    a = iio.imread(frames[-1])
    b = iio.imread(out / "render" / "frames" / frames[-1].name)
    assert a.shape == b.shape and np.array_equal(a, b)
    # other settings, without re-running the physics
    r3 = cli(
        "render",
        out,
        "--field",
        "energy",
        "--magnification",
        "1",
        "--out",
        tmp_path / "e",
        "--quiet",
        "--renderer",
        "raster",
    )
    assert r3.returncode == 0, r3.stderr
    assert len(list((tmp_path / "e" / "frames").glob("energy_*.png"))) == 3  # as a run folder's
    # everything of a render --out DIR is in DIR (issue 15: the GIF went into DIR's parent)
    assert (tmp_path / "e" / "tiny.gif").is_file() and not (tmp_path / "tiny.gif").exists()
    assert {p.name for p in (tmp_path / "e" / "plots").glob("*.png")} == {"energies.png", "crack.png"}
    # and a run folder has its plots
    assert {p.name for p in (out / "plots").glob("*.png")} == {"energies.png", "crack.png"}


def test_force_removes_the_earlier_runs_states_and_frames(tmp_path):
    """scene --force into a used folder: the earlier run's states and frames go, so that
    ``render`` draws only this run's (they were mixed before)."""
    out = tmp_path / "run"
    r = cli("scene", DATA / "tiny.yaml", "--out", out, "--renderer", "raster", "--quiet")
    assert r.returncode == 0, r.stderr
    assert len(list((out / "states").glob("state_*.npz"))) == 3
    r = cli(
        "scene",
        DATA / "tiny.yaml",
        "--out",
        out,
        "--force",
        "--set",
        "output.frames=1",
        "--renderer",
        "raster",
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    assert len(list((out / "states").glob("state_*.npz"))) == 1
    assert len(list((out / "frames").glob("damage_*.png"))) == 1


def _last_broken_bonds(run):
    rows = (Path(run) / "history.csv").read_text().splitlines()
    head = rows[0].split(",")
    return int(float(rows[-1].split(",")[head.index("broken_bonds [-]")]))


def test_broken_bond_fraction_counts_only_the_bonds_the_run_broke(tmp_path):
    """history.csv's broken_bonds, summary.json's broken_bonds and broken_bond_fraction: bonds
    broken by the run; the pre-crack's cut bonds, broken from the start, are precrack_bonds."""
    from cbpd_taichi import schema
    from cbpd_taichi.specimen import build_specimen

    spec = build_specimen(schema.load(DATA / "notched.yaml"))
    n_cut = int(spec.cut.sum()) // 2
    assert n_cut > 50
    # too short to break anything
    out = tmp_path / "short"
    r = cli("scene", DATA / "notched.yaml", "--t-end", "2e-7", "--no-render", "--quiet", "--out", out)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert _last_broken_bonds(out) == 0 and s["broken_bonds"] == 0
    assert s["precrack_bonds"] == n_cut
    assert s["broken_bond_fraction"] == 0.0
    # the crack runs through the ligament
    out = tmp_path / "full"
    r = cli("scene", DATA / "notched.yaml", "--no-render", "--quiet", "--out", out)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    broken = _last_broken_bonds(out)
    assert broken > 500 and s["broken_bonds"] == broken and s["precrack_bonds"] == n_cut
    assert s["n_bonds"] == spec.family.n_bonds // 2
    assert s["broken_bond_fraction"] == pytest.approx(broken / s["n_bonds"], rel=1e-12)


def test_the_run_says_which_renderer_drew_its_frames(tmp_path):
    """With --verbose, --renderer auto prints the back end it chose and why: GGUI where an
    offscreen Vulkan window works (under CI, always), else the rasteriser (printed without
    --verbose too: tests/test_first_hour.py); the MP4 is written where
    imageio-ffmpeg is installed (under CI, always)."""
    from helpers import ci_strict

    from cbpd_taichi import render

    try:
        render.Renderer(size=(64, 32), backend="ggui")
        ggui = True
    except RuntimeError:
        ggui = False
    try:
        import imageio_ffmpeg  # noqa: F401

        mp4 = True
    except ImportError:
        mp4 = False
    if ci_strict():
        assert ggui and mp4, "CI installs software Vulkan and imageio-ffmpeg"
    out = tmp_path / "run"
    r = cli("scene", DATA / "tiny.yaml", "--t-end", "1e-6", "--set", "output.frames=2", "--out", out, "--verbose")
    assert r.returncode == 0, r.stderr
    want = "GGUI back end (auto)" if ggui else "raster back end (auto)"
    assert want in r.stdout, r.stdout
    assert len(list((out / "frames").glob("damage_*.png"))) >= 2
    assert (out / "tiny.mp4").is_file() == mp4


def test_existing_out_is_refused_without_force(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("precious")
    r = cli("scene", DATA / "tiny.yaml", "--out", out, "--no-render", "--quiet")
    assert r.returncode == 2 and "--force" in r.stderr
    assert (out / "keep.txt").read_text() == "precious" and len(list(out.iterdir())) == 1


BAD = [
    ("typo", {"material": {"Ee": 1}}, "material.Ee", "did you mean 'E'"),
    ("wrong type", {"lattice": {"dx": "fine"}}, "lattice.dx", "number"),
    ("wrong unit", {"material": {"E": "30 mm"}}, "material.E", "Pa"),
    ("missing material", {"material": None}, "material", "missing"),
    (
        "empty region",
        {"boundary": [{"type": "fixed", "region": {"type": "rectangle", "x": [1.0, 2.0]}}]},
        "boundary[0].region",
        "selects no particle",
    ),
    ("nu too large", {"material": {"nu": 0.5}}, "material.nu", "< 0.5"),
    ("nu beyond lattice limit", {"material": {"nu": 0.36, "pair_term": "rotation"}}, "nu", "stability limit"),
    ("E <= 0", {"material": {"E": -1.0}}, "material.E", "> 0"),
    ("rho <= 0", {"material": {"rho": 0.0}}, "material.rho", "> 0"),
    ("missing E", {"material": {"E": None}}, "material.E", "missing"),
    (
        "empty geometry",
        {"geometry": {"shapes": [{"type": "rectangle", "x": [0, 1e-5], "y": [0, 1e-5]}]}},
        "geometry.shapes",
        "no lattice point",
    ),
    ("delta below spacing", {"horizon": {"m": 0.5}}, "horizon.m", ">= 1"),
    ("dt above stable", {"time": {"dt": 1e-5, "safety": None}}, "time.dt", "stable time step"),
    (
        "crack outside",
        {"geometry": {"cracks": [{"from": [1.0, 1.0], "to": [2.0, 1.0]}]}},
        "geometry.cracks[0]",
        "cuts no bond",
    ),
]


def _merge(base, over):
    for k, v in over.items():
        if v is None:
            base.pop(k, None)
        elif isinstance(v, dict) and isinstance(base.get(k), dict):
            _merge(base[k], v)
        else:
            base[k] = v
    return base


@pytest.mark.parametrize("case,over,key,text", BAD, ids=[b[0] for b in BAD])
def test_bad_scene_files_give_documented_errors(case, over, key, text, tmp_path):
    raw = yaml.safe_load((DATA / "tiny.yaml").read_text())
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(_merge(raw, over)))
    out = tmp_path / "run"
    r = cli("scene", p, "--out", out, "--no-render", "--quiet")
    assert r.returncode == 2, r.stdout + r.stderr
    assert key in r.stderr and text in r.stderr and str(p) in r.stderr
    assert not out.exists()


def test_unknown_arch_is_refused(tmp_path):
    r = cli("scene", DATA / "tiny.yaml", "--arch", "tpu", "--out", tmp_path / "run")
    assert r.returncode == 2 and "--arch" in r.stderr and "cpu" in r.stderr
    assert not (tmp_path / "run").exists()


def test_overrides_are_validated(tmp_path):
    r = cli("scene", DATA / "tiny.yaml", "--set", "material.nuu=0.3", "--out", tmp_path / "run")
    assert r.returncode == 2 and "material.nuu" in r.stderr and "did you mean 'nu'" in r.stderr


def test_calibrate_json_and_refusal():
    r = cli("calibrate", "--E", "31.37e9", "--nu", "0.2", "--dx", "0.001", "--json")
    assert r.returncode == 0
    d = json.loads(r.stdout)
    for k in ("c_n", "k_t", "w_c", "nu_stable_max", "E_eff", "nu_eff", "shear_anisotropy"):
        assert k in d
    assert d["E_eff"] == pytest.approx(31.37e9, rel=1e-6) and d["nu_eff"] == pytest.approx(0.2, abs=1e-6)
    r = cli("calibrate", "--E", "31.37e9", "--nu", "0.4", "--dx", "0.001", "--pair-term", "rotation")
    assert r.returncode == 2 and "stability limit" in r.stderr and r.stdout == ""
    # the default takes the stretch form of the bond-pair term there, stable for every nu
    r = cli("calibrate", "--E", "31.37e9", "--nu", "0.4", "--dx", "0.001", "--json")
    d = json.loads(r.stdout)
    assert r.returncode == 0 and d["pair"] == "stretch" and d["k_t"] < 0 and d["nu_stable_max"] >= 0.499
    assert d["nu_eff"] == pytest.approx(0.4, abs=1e-9) and d["dt_stable"] < d["dt_bloch"]


def test_taichi_banner_is_silent_unless_verbose(tmp_path):
    """No command prints Taichi's banner lines ("[Taichi] version ...", "Starting on arch")
    unless --verbose is given (anywhere on the line)."""
    for args in (("list",), ("calibrate", "--E", "30e9", "--nu", "0.2", "--dx", "1e-3"), ("scene", "--help")):
        r = cli(*args)
        assert r.returncode == 0, r.stderr
        assert "[Taichi]" not in r.stdout + r.stderr, args
    run = ("scene", DATA / "tiny.yaml", "--t-end", "2e-7", "--no-render", "--quiet", "--out")
    r = cli(*run, tmp_path / "a")
    assert r.returncode == 0, r.stderr
    assert "[Taichi]" not in r.stdout + r.stderr
    r = cli(*run, tmp_path / "b", "--verbose")
    assert r.returncode == 0, r.stderr
    assert "[Taichi] version" in r.stdout and "Starting on arch" in r.stdout


def test_frames_and_frame_every_flags(tmp_path):
    """--frames N and --frame-every S are output.frames / output.frame_every from the command
    line; either replaces the other one the scene file sets (tiny.yaml sets frames: 3)."""
    base = ("scene", DATA / "tiny.yaml", "--t-end", "1.2e-6", "--no-render", "--quiet", "--out")
    r = cli(*base, tmp_path / "n", "--frames", "2")
    assert r.returncode == 0, r.stderr
    cfg = yaml.safe_load((tmp_path / "n" / "config.yaml").read_text())
    assert cfg["output"]["frames"] == 2 and "frame_every" not in cfg["output"]
    # the same states as the scene key itself, and fewer than the file's 3 frames
    r = cli(*base, tmp_path / "s", "--set", "output.frames=2")
    r3 = cli(*base, tmp_path / "3")
    assert r.returncode == 0 and r3.returncode == 0, r.stderr + r3.stderr

    def times(d):
        return [float(np.load(p)["t"]) for p in sorted((tmp_path / d / "states").glob("state_*.npz"))]

    assert times("n") == times("s") and len(times("n")) < len(times("3"))
    r = cli(*base, tmp_path / "e", "--frame-every", "3e-7")
    assert r.returncode == 0, r.stderr
    cfg = yaml.safe_load((tmp_path / "e" / "config.yaml").read_text())
    assert cfg["output"]["frame_every"] == 3e-7
    n_states = len(list((tmp_path / "e" / "states").glob("state_*.npz")))
    assert 4 <= n_states <= 6  # t = 0, every 0.3 us to 1.2 us, and the last state
    for bad in (("--frames", "-1"), ("--frame-every", "0"), ("--frames", "2", "--frame-every", "1e-7")):
        r = cli(*base, tmp_path / "x", *bad)
        assert r.returncode == 2 and not (tmp_path / "x").exists(), (bad, r.stderr)
