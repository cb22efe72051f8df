"""Running a scene: the run folder, history, summary and (optionally) frames.

Run folder (default ``out/<scene>-<timestamp>/``):

* ``config.yaml``  the fully resolved scene (SI units), enough to rerun it;
* ``history.csv``  time series (SI units, see ``HISTORY_COLUMNS``);
* ``summary.json`` scalar results (see ``summarise``);
* ``states/``      compact saved states (npz) at the frame times, for ``render``;
* ``frames/``, ``<scene>.gif`` when rendering is on.
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import time
from pathlib import Path

import numpy as np
import yaml

from . import __version__
from .analysis import CrackTracker, fragments
from .model import SceneError, build_specimen
from .simulation import choose_dt

HISTORY_COLUMNS = [
    ("t", "s"), ("kinetic", "J"), ("strain", "J"), ("external_work", "J"), ("dissipated", "J"),
    ("broken_bonds", "-"), ("crack_tip_x", "m"), ("crack_tip_y", "m"), ("crack_length", "m"),
    ("crack_speed", "m/s"),
]


class RunError(RuntimeError):
    pass


def prepare(scene: dict):
    """Everything that can fail on bad input, before any Taichi work:
    (specimen, dt, dt_stable)."""
    spec = build_specimen(scene)
    if scene["time"].get("solver") == "adr":
        steps = int(scene["time"].get("adr_steps", 1000))
        return spec, scene["time"]["t_end"] / steps, spec.material.stable_dt()
    dt, dt_stable = choose_dt(spec, scene["time"])
    return spec, dt, dt_stable


def make_run_dir(out: str | None, name: str, force: bool) -> Path:
    if out is None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        path = Path("out") / f"{name}-{stamp}"
        k = 1
        while path.exists():
            path = Path("out") / f"{name}-{stamp}-{k}"
            k += 1
    else:
        path = Path(out)
        if path.exists() and any(path.iterdir()) and not force:
            raise RunError(f"--out {path}: the folder exists and is not empty; nothing was written. "
                           "Choose another --out, or add --force to overwrite its run files.")
    path.mkdir(parents=True, exist_ok=True)
    return path


def versions() -> dict:
    import taichi as ti

    return {"cbpd_taichi": __version__, "taichi": ".".join(map(str, ti.__version__)), "numpy": np.__version__,
            "python": platform.python_version()}


def _to_plain(o):
    if isinstance(o, dict):
        return {k: _to_plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_to_plain(v) for v in o]
    if isinstance(o, np.generic):
        return o.item()
    return o


def save_state(path: Path, solver, damage: np.ndarray) -> dict:
    """Compact state for re-rendering: float32 displacement [m], velocity [m/s],
    strain-energy density [J/m^3] and damage; returns the arrays as saved."""
    state = {"t": np.float64(solver.t), "u": solver.displacements().astype(np.float32),
             "v": solver.velocities().astype(np.float32),
             "W": solver.strain_energy_density().astype(np.float32), "damage": damage.astype(np.float32)}
    np.savez_compressed(path, **state)
    return state


class Runner:
    """Runs a validated scene into a run folder."""

    def __init__(self, scene: dict, run_dir: Path, *, spec=None, dt=None, dt_stable=None, quiet=False,
                 progress=True, render=None, arch="cpu", precision="f64"):
        self.scene = scene
        self.dir = Path(run_dir)
        if spec is None:
            spec, dt, dt_stable = prepare(scene)
        self.spec, self.dt, self.dt_stable = spec, dt, dt_stable
        self.quiet, self.progress = quiet, progress
        self.render = render  # callable(runner, frame_index, damage) or None
        self.arch, self.precision = arch, precision
        self.render_time = 0.0

    # ------------------------------------------------------------------
    def run(self) -> dict:
        from .solver import Solver

        sc, spec = self.scene, self.spec
        self.dir.mkdir(parents=True, exist_ok=True)
        (self.dir / "config.yaml").write_text(
            "# fully resolved scene (SI units), written by cbpd_taichi " + __version__ + "\n"
            + yaml.safe_dump(_to_plain(sc), sort_keys=False))
        t0 = time.perf_counter()
        self.solver = solver = Solver(spec, self.dt)
        adr = sc["time"].get("solver") == "adr"
        t_end = float(sc["time"]["t_end"])
        n_steps = max(1, int(math.ceil(t_end / self.dt - 1e-9)))
        out = sc["output"]
        hist_every = out.get("history_every", t_end / 200)
        h_steps = max(1, int(round(hist_every / self.dt)))
        if out.get("frame_every"):
            f_steps = max(1, int(round(out["frame_every"] / self.dt)))
        elif out.get("frames", 0) > 0:
            f_steps = max(1, n_steps // int(out["frames"]))
        else:
            f_steps = None
        an = sc["analysis"]
        origin = an.get("crack_origin")
        if origin is None and spec.cracks:
            origin = spec.cracks[0][1]
        delta = spec.material.delta
        fam = spec.family
        rows = fam.rows()
        damage0 = solver.damage()
        tracker = CrackTracker(spec.x, rows, fam.col, damage0, origin=origin, dx=spec.dx, delta=delta,
                               threshold=an["damage_threshold"], speed_window=an.get("speed_window"),
                               init_length=an.get("init_length"), branch_gap=an.get("branch_gap"))
        (self.dir / "states").mkdir(exist_ok=True)
        hist_f = open(self.dir / "history.csv", "w", newline="")
        writer = csv.writer(hist_f)
        writer.writerow([f"{c} [{u}]" for c, u in HISTORY_COLUMNS])
        status = "ok"
        message = ""
        frame = 0
        rows_written = 0
        last = {}

        def record(damage):
            nonlocal rows_written, last
            e = solver.energies()
            c = tracker.update(solver.t, damage)
            last = {**e, **c}
            writer.writerow([solver.t, e["kinetic"], e["strain"], e["external_work"], e["dissipated"],
                             e["broken_bonds"], c["crack_tip_x"] if c["crack_tip_x"] is not None else "",
                             c["crack_tip_y"] if c["crack_tip_y"] is not None else "", c["crack_length"],
                             c["crack_speed"]])
            rows_written += 1
            return e

        def frame_out(damage):
            nonlocal frame
            state = save_state(self.dir / "states" / f"state_{frame:04d}.npz", solver, damage)
            if self.render is not None:
                t_r = time.perf_counter()
                self.render(self, frame, state)
                self.render_time += time.perf_counter() - t_r
            frame += 1

        damage = damage0
        record(damage)
        if f_steps:
            frame_out(damage)
        bar = _progress(self.quiet or not self.progress, t_end)
        step = 0
        compile_done = None
        with bar as pb:
            task = pb.add_task("run", total=t_end) if pb else None
            while step < n_steps:
                k = min(h_steps - step % h_steps, n_steps - step)
                if f_steps:
                    k = min(k, f_steps - step % f_steps)
                if adr:
                    solver.adr_step(k)
                else:
                    solver.step(k)
                step += k
                if compile_done is None:
                    compile_done = time.perf_counter() - t0
                at_hist = step % h_steps == 0 or step == n_steps
                at_frame = f_steps and (step % f_steps == 0 or step == n_steps)
                if at_hist or at_frame:
                    damage = solver.damage()
                if at_hist:
                    e = record(damage)
                    if not all(math.isfinite(v) for v in (e["kinetic"], e["strain"])) or not np.isfinite(
                            damage).all():
                        status = "diverged"
                        message = (f"non-finite energy at t = {solver.t:.4g} s: the run diverged. Likely causes: "
                                   f"a time step too large (dt = {self.dt:.3g} s, stable {self.dt_stable:.3g} s), "
                                   "nu near the stability limit, or an excessive load.")
                        break
                if at_frame:
                    frame_out(damage)
                if pb:
                    el = time.perf_counter() - t0
                    tl = f"t = {solver.t:9.1f} s (ADR)" if adr else f"t = {solver.t * 1e6:9.2f} us"
                    pb.update(task, completed=solver.t,
                              description=f"{tl}  {solver.n_steps / max(el, 1e-9):7.0f} steps/s")
        hist_f.close()
        if f_steps and (frame == 0 or step % f_steps != 0) and status == "ok":
            frame_out(damage)  # the last state is always saved (and rendered)
        wall = time.perf_counter() - t0
        summary = self.summarise(status, wall, tracker, damage, last, adr, compile_done)
        if message:
            summary["message"] = message
        (self.dir / "summary.json").write_text(json.dumps(_to_plain(summary), indent=2) + "\n")
        return summary

    # ------------------------------------------------------------------
    def summarise(self, status, wall, tracker, damage, last, adr, compile_s) -> dict:
        spec, solver, sc = self.spec, self.solver, self.scene
        e = solver.energies()
        fam = spec.family
        bal = e["kinetic"] + e["strain"] + e["dissipated"] - e["external_work"]
        scale = max(abs(e["external_work"]), e["kinetic"] + e["strain"] + e["dissipated"], 1e-300)
        intact = solver.bond_state()
        n_frag = fragments(spec.n, fam.rows(), fam.col, intact, damage, sc["analysis"]["min_fragment"],
                           sc["analysis"]["fragment_damage"]) if status == "ok" else None
        import taichi as ti

        s = {
            "scene": sc["name"], "status": status,
            "n_particles": spec.n, "n_bonds": fam.n_bonds // 2,
            "dt": solver.dt, "dt_stable": self.dt_stable, "n_steps": solver.n_steps, "t_end": solver.t,
            "wall_time_s": wall, "compile_and_first_chunk_s": compile_s, "render_time_s": self.render_time,
            "t_crack_init": tracker.t_init,
            "crack_speed_max": float(max(tracker.speeds)) if tracker.speeds else 0.0,
            "t_branch": tracker.t_branch,
            "branch_x": None if tracker.branch_xy is None else float(tracker.branch_xy[0]),
            "branch_y": None if tracker.branch_xy is None else float(tracker.branch_xy[1]),
            "crack_length_final": tracker.lengths[-1] if tracker.lengths else 0.0,
            "n_fragments": n_frag,
            "broken_bond_fraction": e["broken_bonds"] / max(fam.n_bonds // 2, 1),
            "energy": {k: e[k] for k in ("kinetic", "strain", "external_work", "dissipated")},
            "energy_balance_error": None if adr else abs(bal) / scale,
            "material": {"c_n": spec.material.c_n, "k_t": spec.material.k_t, "w_c": spec.material.w_c,
                         "G_c": spec.material.Gc, "G_effective": spec.material.G_effective,
                         "critical_energy": spec.material.critical_energy},
            "arch": self.arch, "precision": self.precision,
            "versions": versions(),
            "units": {"time": "s", "length": "m", "speed": "m/s", "energy": "J", "c_n": "J/m^7",
                      "k_t": "J/m^9", "w_c": "J/m^6", "G_c": "J/m^2"},
        }
        if adr:
            r = solver.residual()
            s["solver"] = "adr"
            s["residual_force_norm"] = r["free"]
            s["residual_relative"] = r["relative"]
        if sc.get("reference"):
            s["paper"] = sc["reference"]
        s["arch_detail"] = str(ti.lang.impl.current_cfg().arch)
        return s


class _NullBar:
    def __enter__(self):
        return None

    def __exit__(self, *a):
        return False


def _progress(disabled: bool, total: float):
    if disabled:
        return _NullBar()
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    return Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                    TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), transient=False)


def env_threads():
    return os.cpu_count()
