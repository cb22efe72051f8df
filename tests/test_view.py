"""The interactive viewer (`view` command): no-display refusal, Viewer logic, offscreen drawing."""

import argparse
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import require

from cbpd_taichi import view

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.yaml"
SIZE = (640, 360)
SPF = 5


def _parser():
    p = argparse.ArgumentParser(prog="python -m cbpd_taichi")
    view.add_parser(p.add_subparsers(dest="command", required=True))
    return p


# ----------------------------------------------------------------------------- command line, no display


def test_parser_arguments_and_defaults():
    a = _parser().parse_args(
        [
            "view",
            "tiny",
            "--set",
            "a.b=1",
            "--set",
            "c=2",
            "--arch",
            "cpu",
            "--t-end",
            "2e-6",
            "--steps-per-frame",
            "7",
            "--size",
            "800x450",
        ]
    )
    assert a.scene == "tiny" and a.set == ["a.b=1", "c=2"] and a.arch == "cpu" and a.t_end == 2e-6
    assert a.steps_per_frame == 7 and a.size == (800, 450) and a.func is view.main_view
    d = _parser().parse_args(["view", "tiny"])
    assert d.set is None and d.t_end is None and d.steps_per_frame is None and d.size is None
    with pytest.raises(SystemExit):
        _parser().parse_args(["view", "tiny", "--size", "big"])


def test_display_detection_is_pure_env():
    assert view.display_available({}, "linux")[0] is False
    assert "DISPLAY" in view.display_available({}, "linux")[1]
    assert view.display_available({"WAYLAND_DISPLAY": "wayland-0"}, "linux")[0] is True
    assert view.display_available({}, "darwin")[0] is True
    assert view.display_available({}, "win32")[0] is True


def test_no_display_exits_2_with_headless_command_and_no_taichi(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    code = (
        "import argparse, sys\n"
        "from cbpd_taichi import view\n"
        f"a = argparse.Namespace(scene={str(TINY)!r}, set=['material.G_c=6'], arch='cpu', t_end=2e-06,\n"
        "                        steps_per_frame=None, size=None)\n"
        "rc = view.main_view(a)\n"
        "print('TAICHI_IMPORTED' if 'taichi' in sys.modules else 'NO_TAICHI')\n"
        "sys.exit(rc)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "NO_TAICHI" in r.stdout  # refused before importing (let alone starting) Taichi
    assert "display" in r.stderr.lower()
    assert f"python -m cbpd_taichi scene {TINY} --set material.G_c=6 --t-end 2e-06" in r.stderr
    assert "GIF" in r.stderr
    assert list(tmp_path.iterdir()) == []  # wrote nothing


def test_bad_scene_is_reported_before_the_display_check(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-c",
            "import argparse, sys; from cbpd_taichi import view; "
            "sys.exit(view.main_view(argparse.Namespace(scene='no_such_scene', set=None, arch='cpu', "
            "t_end=None, steps_per_frame=None, size=None)))",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert r.returncode == 2 and "error" in r.stderr and "no_such_scene" in r.stderr


def test_key_translation():
    assert view.translate_key("m") == "m" and view.translate_key("m", shift=True) == "M"
    assert view.translate_key("f", shift=True) == "F"
    assert view.translate_key(" ") == " " and view.translate_key("Right") == "Right"
    assert view.translate_key("Escape", shift=True) == "Escape"
    assert view.translate_key("Key_46") == "." and view.translate_key("Key_61", shift=True) == "+"


# ----------------------------------------------------------------------------- Viewer logic


@pytest.fixture(scope="module")
def tiny():
    from cbpd_taichi import cli, run
    from cbpd_taichi.solver import Solver

    _, scene = cli._load_scene(argparse.Namespace(scene=str(TINY), set=None, t_end=None))
    spec, dt, _ = run.prepare(scene)
    return scene, spec, Solver(spec, dt)


@pytest.fixture
def viewer(tiny, tmp_path):
    scene, spec, solver = tiny
    solver.reset_state()
    return view.Viewer(
        solver,
        spec,
        name=scene["name"],
        t_end=scene["time"]["t_end"],
        size=SIZE,
        steps_per_frame=SPF,
        magnification=scene["output"]["magnification"],
        out_dir=tmp_path,
    )


def test_play_pause_and_advance(viewer):
    s = viewer.solver
    assert viewer.playing
    assert viewer.handle_key(" ") == "toggle" and not viewer.playing
    assert viewer.advance() == 0 and s.n_steps == 0  # paused: nothing happens
    viewer.handle_key(" ")
    assert viewer.playing
    assert viewer.advance() == SPF and s.n_steps == SPF


def test_single_step_is_one_frame_of_steps_and_pauses(viewer):
    s = viewer.solver
    assert viewer.handle_key(".") == "step"
    assert s.n_steps == SPF and not viewer.playing
    assert s.t == pytest.approx(SPF * s.dt)
    assert viewer.handle_key("Right") == "step" and s.n_steps == 2 * SPF


def test_stops_at_t_end_and_stays_paused(viewer):
    s = viewer.solver
    viewer.t_end = 12 * s.dt  # 5 + 5 + 2 steps
    viewer.n_total = 12
    assert [viewer.advance() for _ in range(3)] == [5, 5, 2]
    assert viewer.finished and not viewer.playing and s.n_steps == 12
    assert viewer.advance() == 0 and viewer.handle_key(".") == "step" and s.n_steps == 12
    viewer.handle_key(" ")
    assert not viewer.playing  # cannot play past t_end
    assert "t_end reached" in viewer.hud_text()


def test_field_cycling_order(viewer):
    seen = [viewer.field]
    for _ in range(6):
        assert viewer.handle_key("f") == "field"
        seen.append(viewer.field)
    assert seen == ["damage", "energy", "displacement", "ux", "uy", "velocity", "damage"]
    viewer.handle_key("F")
    assert viewer.field == "velocity"
    for _ in range(6):  # every field can be computed and coloured
        viewer.handle_key("f")
        pos, col = viewer.frame_data()
        assert col.shape == (viewer.spec.n, 3) and np.all((col >= 0) & (col <= 1))


def test_magnification_steps(viewer):
    assert viewer.magnification == 10  # the scene's 20 snaps to the nearest level
    mags = []
    for k in ("m", "m", "m", "M", "M", "M", "M", "+", "-", "Up", "Down"):
        viewer.handle_key(k)
        mags.append(viewer.magnification)
    assert mags == [100, 1000, 1000, 100, 10, 1, 1, 10, 1, 10, 1]
    assert view.MAGNIFICATIONS == (1, 10, 100, 1000)


def test_magnification_moves_particles(viewer):
    for _ in range(6):
        viewer.handle_key(".")
    m0 = viewer.magnification
    p0, _ = viewer.frame_data()
    viewer.handle_key("m")
    p1, _ = viewer.frame_data()
    assert viewer.magnification == 10 * m0
    u = viewer.solver.displacements()
    k = int(np.argmax(np.abs(u[:, 1])))
    assert abs(u[k, 1]) > 0
    assert (p1[k, 1] - p0[k, 1]) * SIZE[1] == pytest.approx(9 * m0 * u[k, 1] * viewer.scale, rel=1e-3)


def test_restart_resets_time_and_displacements(viewer):
    s = viewer.solver
    for _ in range(4):
        viewer.handle_key(".")
    assert s.t > 0 and np.abs(s.displacements()).max() > 0
    assert viewer.handle_key("r") == "restart"
    assert s.t == 0.0 and s.n_steps == 0
    assert np.all(s.displacements() == 0) and np.all(s.velocities() == 0)
    assert "t = 0.000 us" in viewer.hud_text()


def test_hud_text(viewer):
    viewer.handle_key(".")
    text = viewer.hud_text()
    for part in ("t = ", " us", "step 5/", "broken bonds", "steps/s", "damage", "magnification x10", "paused"):
        assert part in text, (part, text)
    assert viewer.steps_per_second > 0
    h = viewer.help_text()
    for part in ("space", "Right", "f", "m/M", "r restart", "s screenshot", "Esc"):
        assert part in h


def test_other_keys(viewer):
    assert viewer.handle_key("q") == "quit" and viewer.handle_key("Escape") == "quit"
    assert viewer.handle_key("s") == "screenshot" and viewer.screenshot_pending
    assert viewer.handle_key("x") is None and viewer.handle_key("Shift") is None


def test_positions_keep_the_aspect_ratio(viewer):
    pos, _ = viewer.frame_data()  # undeformed at t = 0
    W, H = SIZE
    assert pos.min() >= 0 and pos[:, 0].max() <= 1 and pos[:, 1].max() * H <= H - view.HUD_PX
    span_px = np.ptp(pos, axis=0) * np.array(SIZE)
    span_m = np.ptp(viewer.spec.x, axis=0)
    assert span_px[0] / span_px[1] == pytest.approx(span_m[0] / span_m[1], rel=1e-4)


# ----------------------------------------------------------------------------- offscreen GGUI


@pytest.fixture
def offscreen_window(tmp_path, monkeypatch):
    from cbpd_taichi import render

    monkeypatch.chdir(tmp_path)  # Dear ImGui may write imgui.ini into the cwd
    try:
        win = render._acquire_window(SIZE)  # the process's one shared window (see render.py)
    except RuntimeError as exc:
        require(False, f"GGUI offscreen window ({exc})", "apt-get install mesa-vulkan-drivers libvulkan1")
    yield win
    render._release_window()


def test_draw_offscreen_and_screenshot(viewer, offscreen_window, tmp_path):
    import imageio.v3 as iio

    from cbpd_taichi.render import colormap

    win = offscreen_window
    viewer.draw(win.get_canvas())
    viewer.draw_hud(win.get_gui())
    img = win.get_image_buffer_as_numpy()  # (W, H, 4), y up
    assert img.shape[:2] == SIZE
    rgb = np.rint(np.clip(img[:, :, :3], 0, 1) * 255).astype(int)
    # the centre of the (undamaged) right half of the plate is drawn in the damage-0 colour
    pos, _ = viewer.frame_data()
    k = int(np.argmin(np.linalg.norm(viewer.spec.x - [0.015, 0.0025], axis=1)))
    px, py = int(pos[k, 0] * SIZE[0]), int(pos[k, 1] * SIZE[1])
    np.testing.assert_allclose(rgb[px, py], colormap(np.array([0.0]), 0, 1)[0], atol=2)
    assert np.all(rgb[2, SIZE[1] // 3] == 255)  # white background left of the plate
    # screenshots: numbered PNGs of the window size
    p0 = viewer.save_screenshot(win)
    p1 = viewer.save_screenshot(win)
    assert p0 == tmp_path / "screenshot_tiny_0.png" and p1 == tmp_path / "screenshot_tiny_1.png"
    a = iio.imread(p0)
    assert a.shape[:2] == (SIZE[1], SIZE[0]) and p0.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not viewer.screenshot_pending
