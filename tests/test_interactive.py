"""The interactive viewer's session (cbpd_taichi/interactive.py, events.py) driven by abstract
events, without a display: each tool against an independent statement, and a saved session
replayed headlessly, bitwise."""

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from cbpd_taichi import cli, schema, view
from cbpd_taichi.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.yaml"
SIZE = (900, 400)


def make_viewer(tmp_path, scene=None):
    v = view.interactive_viewer(scene or schema.load(TINY), SIZE, out_dir=tmp_path, steps_per_frame=10)
    return v, v.session


def drag(ses, p0, p1):
    ses.mouse_press(*ses.window(p0))
    ses.mouse_move(*ses.window(p1))
    ses.mouse_release(*ses.window(p1))


def crossing(x, fam, p0, p1):
    """The directed bonds whose segment meets the closed segment p0-p1 (the test's own
    statement: orientations of the four end points, touching counts, collinear does not)."""
    a, b = x[fam.rows()], x[fam.col]
    p0, p1 = np.asarray(p0), np.asarray(p1)

    def orient(o, q, r):
        return (q[..., 0] - o[..., 0]) * (r[..., 1] - o[..., 1]) - (q[..., 1] - o[..., 1]) * (r[..., 0] - o[..., 0])

    d1, d2 = orient(p0, p1, a), orient(p0, p1, b)
    d3, d4 = orient(a, b, p0[None]), orient(a, b, p1[None])
    return (d1 * d2 <= 0) & (d3 * d4 <= 0) & ~((d1 == 0) & (d2 == 0))


def test_window_and_world_coordinates_are_inverse(tmp_path):
    v, ses = make_viewer(tmp_path)
    p = np.array([0.0123, 0.0047])
    np.testing.assert_allclose(ses.world(*ses.window(p)), p, rtol=1e-12)
    x, y = ses.window(v.spec.x[0])
    assert v.in_particle_area(x, y)
    assert not v.in_particle_area(0.99, 0.5)  # the panel


def test_scalpel_breaks_exactly_the_bonds_across_it_and_books_them(tmp_path):
    v, ses = make_viewer(tmp_path)
    v.handle_key(".")
    s = v.solver
    ses.set_tool("scalpel")
    p0, p1 = (0.0121, -0.001), (0.0121, 0.0061)
    x = s.positions()
    before = s.state.bond.to_numpy()[: s.n_bonds].copy()
    e0 = s.energies()
    drag(ses, p0, p1)
    after = s.state.bond.to_numpy()[: s.n_bonds]
    want = crossing(x, s.spec.family, p0, p1) & (before == 1)
    assert want.sum() > 20
    np.testing.assert_array_equal((before == 1) & (after == 0), want)
    np.testing.assert_array_equal(after[~want], before[~want])
    e1 = s.energies()
    # the strain energy that went with the bonds is dissipated: the balance is unchanged
    held = lambda e: e["kinetic"] + e["strain"] + e["dissipated"]  # noqa: E731
    assert held(e1) == pytest.approx(held(e0), rel=1e-12, abs=1e-18)
    assert e1["dissipated"] > e0["dissipated"]
    assert ses.events[-1]["type"] == "cut" and ses.events[-1]["step"] == 10


def test_scalpel_before_the_start_adds_a_precrack(tmp_path):
    def rebuild(scene):
        v.rebuild(scene)

    v, ses = make_viewer(tmp_path)
    ses.rebuild_fn = rebuild
    ses.set_tool("scalpel")
    n_cut = int(v.solver.spec.cut.sum())
    drag(ses, (0.015, -0.001), (0.015, 0.003))
    assert ses.events == [] and len(ses.scene["geometry"]["cracks"]) == 2
    assert int(v.solver.spec.cut.sum()) > n_cut


def test_hammer_kick_energy_is_the_booked_work(tmp_path):
    v, ses = make_viewer(tmp_path)
    v.handle_key(".")
    s = v.solver
    ses.set_tool("hammer")
    ses.hammer_speed, ses.hammer_angle, ses.hammer_radius = 7.0, 30.0, 0.0012
    c = np.array([0.016, 0.005])
    v0 = s.velocities().copy()
    w0 = s.energies()["external_work"]
    ses.mouse_press(*ses.window(c))
    x = s.positions()
    sel = np.einsum("ij,ij->i", x - c, x - c) <= 0.0012**2
    assert sel.sum() >= 9
    dv = 7.0 * np.array([np.cos(np.radians(30.0)), np.sin(np.radians(30.0))])
    np.testing.assert_allclose(s.velocities()[sel], v0[sel] + dv, rtol=1e-12)
    np.testing.assert_array_equal(s.velocities()[~sel], v0[~sel])
    m = s.rho * s.spec.vol
    gain = 0.5 * np.sum(m[sel] * ((v0[sel] + dv) ** 2).sum(1) - m[sel] * (v0[sel] ** 2).sum(1))
    assert s.energies()["external_work"] - w0 == pytest.approx(gain, rel=1e-10)


def test_load_slider_shows_in_history_from_then_on(tmp_path):
    """A slider change is a set event: the headless run of the saved session writes the load's
    value into history.csv, the old value before the event's step, the new one from it on."""
    v, ses = make_viewer(tmp_path)
    for _ in range(3):
        v.handle_key(".")
    ses.set_load(0, 0.5)
    assert ses.events[-1] == {"type": "set", "key": "boundary.0.value", "value": 0.5, "step": 30, "t": v.solver.t}
    path = ses.save_scene(tmp_path / "s.yaml")
    out = tmp_path / "run"
    assert cli.main(["scene", str(path), "--out", str(out), "--no-render", "--quiet", "--t-end", "1e-5"]) == 0
    import csv

    rows = list(csv.DictReader((out / "history.csv").open()))
    t_ev = ses.events[-1]["t"]
    vals = [(float(r["t [s]"]), float(r["boundary.0.value [m/s]"])) for r in rows]
    assert all(val == 2.0 for t, val in vals if t < t_ev - 1e-15)
    assert all(val == 0.5 for t, val in vals if t >= t_ev - 1e-15)
    assert any(t < t_ev for t, _ in vals) and any(t > t_ev for t, _ in vals)


def test_refused_material_leaves_the_running_state(tmp_path):
    v, ses = make_viewer(tmp_path)
    ses.rebuild_fn = v.rebuild
    for _ in range(2):
        v.handle_key(".")
    s = v.solver
    st = {k: a.copy() for k, a in s.get_state().items() if isinstance(a, np.ndarray)}
    assert not ses.apply_material({**ses.material, "nu": 0.7})  # outside (-1, 0.5)
    assert "refused" in ses.message and "nu" in ses.message
    assert v.solver is s
    for k, a in s.get_state().items():
        if isinstance(a, np.ndarray) and a.dtype.kind != "U":
            assert a.tobytes() == st[k].tobytes(), k
    # an accepted change recalibrates and restarts
    assert ses.apply_material({**ses.material, "E": 60e9})
    assert v.solver is not s and v.solver.n_steps == 0
    assert v.solver.spec.material.E == 60e9


def test_saved_session_replays_bitwise(tmp_path):
    """Several event kinds in one session (cut, kick, set, launch, pin), saved as a scene and
    run headlessly to the same step: the same state, bitwise, as the window had."""
    v, ses = make_viewer(tmp_path)
    s = v.solver
    v.handle_key(".")
    ses.set_tool("scalpel")
    drag(ses, (0.0121, -0.001), (0.0121, 0.003))
    v.handle_key(".")
    ses.set_tool("hammer")
    ses.mouse_press(*ses.window((0.018, 0.008)))
    v.handle_key(".")
    ses.set_load(1, -1.5)
    ses.set_tool("launch")
    ses.launch_radius, ses.launch_density = 0.001, 7800.0
    drag(ses, (0.01, 0.0135), (0.01, 0.0125))
    v.handle_key(".")
    ses.set_tool("pin")
    drag(ses, (0.0185, -0.001), (0.021, 0.002))
    for _ in range(4):
        v.handle_key(".")
    kinds = [e["type"] for e in ses.events]
    assert kinds == ["cut", "kick", "set", "launch", "pin"], kinds
    n = s.n_steps
    path = ses.save_scene()
    assert path.parent == tmp_path and path.name.startswith("tiny_session_")
    raw = yaml.safe_load(path.read_text())
    assert [e["type"] for e in raw["events"]] == kinds
    sc = schema.load(path)
    sim = Simulation.from_scene(sc)
    sim.step(n)
    a, b = s.get_state(), sim.solver.get_state()
    for k in ("u", "v", "acc", "state", "work", "diss"):
        assert a[k].tobytes() == b[k].tobytes(), k
    imp_a = next(t for t in s.terms if hasattr(t, "imps"))
    imp_b = next(t for t in sim.solver.terms if hasattr(t, "imps"))
    np.testing.assert_array_equal(imp_a.X[0], imp_b.X[0])
    np.testing.assert_array_equal(imp_a.V[0], imp_b.V[0])
    # the energy balance of the session holds (every tool booked its work)
    e = s.energies()
    held = e["kinetic"] + e["strain"] + e["dissipated"] + e["contact"] + e["friction"] + e["impactor_kinetic"]
    assert abs(held - e["external_work"]) < 0.02 * e["external_work"]


def test_save_never_overwrites(tmp_path):
    v, ses = make_viewer(tmp_path)
    p = ses.save_scene()
    q = ses.save_scene()
    assert p != q and p.exists() and q.exists()
    with pytest.raises(FileExistsError):
        ses.save_scene(p)


def test_events_are_validated(tmp_path):
    raw = yaml.safe_load(TINY.read_text())
    bad = copy.deepcopy(raw)
    bad["events"] = [{"type": "set", "step": 3, "key": "boundary.2.value", "value": 1.0}]  # a no_fail condition
    with pytest.raises(schema.SceneFileError, match=r"events\[0\]\.key"):
        schema.validate(bad, "x.yaml")
    bad["events"] = [{"type": "kick", "center": [0, 0], "radius": 0.001, "velocity": [1, 0]}]  # no step or t
    with pytest.raises(schema.SceneFileError, match="step"):
        schema.validate(bad, "x.yaml")
    bad["events"] = [{"type": "kik", "step": 1}]
    with pytest.raises(schema.SceneFileError, match="did you mean 'kick'"):
        schema.validate(bad, "x.yaml")


def test_recording_writes_a_run_folder(tmp_path):
    v, ses = make_viewer(tmp_path)
    ses.toggle_recording()
    rec = ses.recorder.dir
    for _ in range(3):
        v.handle_key(".")
        ses.recorder.sample(force=True)
    ses.toggle_recording()
    for name in ("config.yaml", "history.csv", "summary.json"):
        assert (rec / name).is_file(), name
    assert len(list((rec / "frames").glob("damage_*.png"))) >= 4
    assert (rec / "tiny.gif").is_file()
    assert schema.load(rec / "config.yaml")["name"] == "tiny"
    assert ses.recorder is None and rec.is_dir()


def test_recording_never_opens_a_second_ggui_window(tmp_path):
    """The live viewer holds the process's one GGUI window; the recorder draws with the
    rasteriser, so no offscreen window appears beside it (two crash Taichi 1.7)."""
    from cbpd_taichi import render

    v, ses = make_viewer(tmp_path)
    render._release_window()
    ses.toggle_recording()
    assert ses.recorder.frames.renderer.backend == "raster"
    assert render._WINDOW["window"] is None
    ses.toggle_recording()


def test_real_window_under_xvfb_draws_the_panel_and_the_tools(tmp_path):
    """The viewer in a real GGUI window (Xvfb, the software Vulkan driver), driven by
    tools/viewer_demo.py: a few frames, the scalpel, the hammer, a launched disc, a screenshot
    read back: the panel (ImGui's dark window) at the right, the field's colours on the
    particles; and the saved session is a valid scene with the three events. (GGUI draws its
    ImGui widgets only in ``window.show()``, which an offscreen window of Taichi 1.7 cannot do:
    it crashes, so this needs a display.)"""
    import shutil
    import sys

    import imageio.v3 as iio
    from helpers import require, run_group

    from cbpd_taichi.render import colormap

    require(shutil.which("xvfb-run") is not None, "xvfb-run (a virtual X display)", "apt-get install xvfb")
    r = run_group(
        [
            "xvfb-run",
            "-a",
            "-s",
            "-screen 0 1600x1100x24",
            sys.executable,
            str(ROOT / "tools" / "viewer_demo.py"),
            str(TINY),
            "--out",
            str(tmp_path),
            "--frames",
            "4",
        ],
        timeout=600,
        cwd=tmp_path,
    )
    require(r.returncode == 0 or "Vulkan" not in r.stderr, "a Vulkan driver", "apt-get install mesa-vulkan-drivers")
    assert r.returncode == 0, r.stderr[-3000:]
    assert "events ['cut', 'kick', 'launch']" in r.stdout, r.stdout
    img = iio.imread(tmp_path / "viewer.png")[:, :, :3].astype(int)
    H, W = img.shape[:2]
    panel = img[view.HUD_PX : H - 10, W - view.PANEL_PX + 10 : W - 10]
    assert (panel.max(axis=2) < 120).mean() > 0.5, "no dark ImGui panel at the right"
    field = img[view.HUD_PX : H - 10, : W - view.PANEL_PX].reshape(-1, 3)
    blue = colormap(np.array([0.0]), 0, 1)[0]
    assert (np.abs(field - blue).max(axis=1) <= 3).mean() > 0.1, "no particles in the damage-0 colour"
    saved = sorted(tmp_path.glob("tiny_session_*.yaml"))
    assert saved and [e["type"] for e in schema.load(saved[0])["events"]] == ["cut", "kick", "launch"]


def test_pin_holds_exactly_the_particles_in_the_rectangle(tmp_path):
    v, ses = make_viewer(tmp_path)
    v.handle_key(".")
    s = v.solver
    ses.set_tool("pin")
    x = s.positions()
    lo, hi = np.array([0.0142, 0.0031]), np.array([0.0177, 0.0064])
    drag(ses, lo, hi)
    want = np.all((x >= lo) & (x <= hi), axis=1)  # closed; no particle there had a velocity condition
    assert want.sum() > 20
    np.testing.assert_array_equal(s.spec.vgroup == s.spec.pin_group, want)
    v.handle_key(".")
    np.testing.assert_array_equal(s.velocities()[want], 0.0)  # held at rest
    # no-fail instead: the intact bonds with an end inside become unbreakable
    ses.pin_no_fail = True
    lo2, hi2 = np.array([0.002, 0.0003]), np.array([0.004, 0.0012])
    drag(ses, lo2, hi2)
    x = s.positions()
    sel = np.all((x >= lo2) & (x <= hi2), axis=1)
    fam = s.spec.family
    st = s.state.bond.to_numpy()[: s.n_bonds]
    ends = sel[fam.rows()] | sel[fam.col]
    assert ends.any() and np.all(st[ends] != 1)


def test_open_another_scene_in_the_window(tmp_path):
    v, ses = make_viewer(tmp_path)
    v.handle_key(".")
    v.open_scene(str(ROOT / "tests" / "data" / "notched.yaml"))
    assert v.name == "notched" and v.solver.n_steps == 0 and v.session.scene["name"] == "notched"
    assert v.session.events == [] and "opened" in v.session.message
    v.open_scene("no_such_scene")
    assert v.name == "notched" and "refused" in v.session.message
