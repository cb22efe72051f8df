"""Command line: ``python -m cbpd_taichi <command> ...``."""

from __future__ import annotations

import argparse
import json
import math
import sys

from . import models
from .constants import (
    ARCHS,
    CALIBRATIONS,
    FAMILY_RULES,
    FIELDS,
    LATTICES,
    PAIR_TERMS,
    PLANES,
    PRECISIONS,
    RENDERERS,
)
from .errors import InputError, report_input_error

#: calibrate's options -> (the scene key they set, unit, default without a scene); a default of
#: None is required (nu: for a model that is not bound to one, ``BondModel.fixed_nu``), "dx"
#: means the lattice spacing
CALIBRATE_INPUTS = {
    "E": ("material.E", "Pa", None),
    "nu": ("material.nu", "1", None),
    "rho": ("material.rho", "kg/m^3", 2400.0),
    "G_c": ("material.G_c", "J/m^2", 1.0),
    "K_Ic": ("material.K_Ic", "Pa m^0.5", None),
    "dx": ("lattice.dx", "m", None),
    "m": ("horizon.m", "1", 3.0),
    "thickness": ("material.thickness", "m", "dx"),
    "lattice": ("lattice.type", "", LATTICES[0]),
    "family": ("horizon.family", "", FAMILY_RULES[0]),
    "plane": ("material.plane", "", PLANES[0]),
    "calibration": ("material.calibration", "", CALIBRATIONS[0]),
    "model": ("material.model", "", models.DEFAULT),
    "pair_term": ("material.pair_term", "", PAIR_TERMS[0]),
}


def _calibration_material(args):
    """(Material, the inputs used {name: value}, the names that took their defaults, the scene or
    None) of ``calibrate``'s arguments: a scene file (its values, the options given and --set
    applied over them) or the options alone (the rest defaults)."""
    from . import registry
    from .material import Material
    from .specimen import material_of

    given = {k: getattr(args, k) for k in CALIBRATE_INPUTS if getattr(args, k) is not None}
    if args.G_c is not None and args.K_Ic is not None:
        raise InputError("give --G_c or --K_Ic, not both", file="calibrate")
    if args.scene:
        sets = list(args.set or ())
        for k, v in given.items():
            key = CALIBRATE_INPUTS[k][0]
            sets.append(f"{key}={v}")
            if k in ("G_c", "K_Ic"):  # the one given replaces the scene's toughness
                other = "material.K_Ic" if k == "G_c" else "material.G_c"
                sets.append(f"{other}=null")
            if k == "m":
                sets.append("horizon.delta=null")
        _, scene = registry.load(args.scene, sets)
        m = material_of(scene)
        return m, _material_inputs(m), [], scene
    if args.set:
        raise InputError("--set needs a scene: calibrate SCENE --set key.path=value", file="calibrate")
    missing = [k for k in ("E", "dx") if k not in given]
    if (
        "nu" not in given
        and models.get(given.get("model", models.DEFAULT)).fixed_nu(given.get("plane", PLANES[0])) is None
    ):
        missing.append("nu")
    if missing:
        raise InputError(
            f"missing {', '.join('--' + k for k in missing)}: give them, or a scene (calibrate SCENE)",
            file="calibrate",
        )
    defaults = [k for k, (_, _, d) in CALIBRATE_INPUTS.items() if k not in given and d is not None]
    defaults += ["critical_energy", "bond_energy"]  # (no options: the scene keys' defaults)
    v = {k: given.get(k, d) for k, (_, _, d) in CALIBRATE_INPUTS.items()}
    if v["thickness"] == "dx":
        v["thickness"] = v["dx"]
    if "K_Ic" in given:
        v["G_c"] = None
        defaults.remove("G_c")
    m = Material(
        E=v["E"],
        nu=v["nu"],
        rho=v["rho"],
        G_c=v["G_c"],
        K_Ic=v["K_Ic"],
        thickness=v["thickness"],
        delta=v["m"] * v["dx"],
        dx=v["dx"],
        lattice=v["lattice"],
        family_rule=v["family"],
        plane=v["plane"],
        calibration=v["calibration"],
        model=v["model"],
        pair_term=v["pair_term"],
    )
    return m, _material_inputs(m), defaults, None


def _material_inputs(m) -> dict:
    """Every input of a calibration, as the material holds it (SI)."""
    return {
        "E": m.E,
        "nu": m.nu,
        "rho": m.rho,
        "G_c": m.Gc,
        "dx": m.dx,
        "m": m.delta / m.dx,
        "delta": m.delta,
        "thickness": m.thickness,
        "lattice": m.lattice,
        "family": m.family_rule,
        "plane": m.plane,
        "calibration": m.calibration,
        "model": m.model,
        "pair_term": m.pair_term,
        "critical_energy": m.critical_energy,
        "bond_energy": m.bond_energy,
    }


def _calibrate(args) -> int:
    from .material import MaterialError
    from .simulation import choose_dt

    try:
        m, used, defaults, scene = _calibration_material(args)
        eff = m.effective()
        limit = m.nu_stable_max() if models.get(m.model).has_pair else None
        dt_scene = None
        if scene is not None and scene["time"].get("solver") != "adr":
            from .specimen import resolve_contact

            _contact, _params = resolve_contact(scene.get("contact"), float(scene["lattice"]["dx"]))

            class _Spec:  # choose_dt reads the material and whether contact shortens the step
                material = m
                contact = _contact
                contact_params = _params
                impactors = scene.get("impactors") or []

            dt_scene = choose_dt(_Spec, scene["time"])[0]
    except MaterialError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except InputError as e:
        return report_input_error(e, args.scene or "calibrate")
    out = {
        "c_n": m.c_n,
        "k_t": m.k_t,
        "pair": m.pair,
        "w_c": m.w_c,
        "G_c": m.Gc,
        "nu_stable_min": -1.0,
        "nu_stable_max": limit,
        "E_eff": eff["E_eff"],
        "nu_eff": eff["nu_eff"],
        "shear_anisotropy": eff["shear_anisotropy"],
        "C11": eff["C11"],
        "C12": eff["C12"],
        "C44": eff["C44"],
        # C44 / ((C11 - C12)/2) recalibrated at other horizons m (delta = m dx) on this lattice
        "shear_anisotropy_by_m": {f"{k:g}": v for k, v in m.shear_anisotropy_by_m().items()},
        "dt_stable": m.stable_dt(),
        "dt_bloch": m.bloch_dt(),
        "units": {
            "c_n": "J/m^7",
            "k_t": "J/m^9",
            "w_c": "J/m^6",
            "G_c": "J/m^2",
            "E_eff": "Pa",
            "C11": "Pa",
            "C12": "Pa",
            "C44": "Pa",
            "dt_stable": "s",
            "dt_bloch": "s",
        },
        "input": used,
        "defaults": defaults,
        "scene": None if scene is None else scene["name"],
        "dt_scene": dt_scene,
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(
        f"{m.model} material, plane {m.plane}, {m.lattice} lattice dx = {m.dx:g} m, m = {used['m']:g} "
        f"(delta = {m.delta:g} m), family {m.family_rule}, {m.calibration} calibration"
        + (f" (scene {scene['name']})" if scene is not None else "")
    )
    units = {"E": "Pa", "rho": "kg/m^3", "G_c": "J/m^2", "dx": "m", "delta": "m", "thickness": "m"}
    shown = []
    for k, v in used.items():
        txt = f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
        txt += f" {units[k]}" if k in units else ""
        shown.append(txt + (" (default)" if k in defaults else ""))
    print("  inputs: " + ", ".join(shown))
    print(
        f"  c_n = {m.c_n:.6g} J/m^7   k_t = {m.k_t:.6g} J/m^9 ({m.pair} form of the bond-pair term)   "
        f"w_c = {m.w_c:.6g} J/m^6"
    )
    if limit is not None:
        form = "the paper's rotation form" if m.pair_term == "rotation" else "pair_term auto"
        print(f"  stable Poisson's ratio on this lattice ({form}): -1 < nu <= {limit:.4f}")
    print(
        f"  measured on the lattice: E_eff = {eff['E_eff']:.6g} Pa ({eff['E_eff'] / m.E:.4f} E), "
        f"nu_eff = {eff['nu_eff']:.4f}, C44/((C11-C12)/2) = {eff['shear_anisotropy']:.4f}"
    )
    half = 0.5 * (eff["C11"] - eff["C12"])
    by_m = ", ".join(
        f"m = {k}: " + ("refused" if v is None else f"{v:.4f}") for k, v in out["shear_anisotropy_by_m"].items()
    )
    print(
        f"  shear anisotropy of the lattice: C44 = {eff['C44']:.6g} Pa against (C11 - C12)/2 = {half:.6g} Pa, "
        f"C44 {abs(1 - eff['shear_anisotropy']):.2%} {'below' if eff['shear_anisotropy'] < 1 else 'above'} the "
        f"isotropic value (shear in the lattice axes; at other horizons, recalibrated: {by_m})"
    )
    print(
        f"  stable time step (Eq. 47 with bond-pair term) {out['dt_stable']:.4g} s "
        f"(exact periodic-lattice limit {out['dt_bloch']:.4g} s)"
    )
    if dt_scene is not None:
        print(f"  the scene's time step: dt = {dt_scene:.4g} s ({dt_scene / out['dt_stable']:.4g} x the stable step)")
    return 0


def _bench(args) -> int:
    from . import bench

    if args.all:
        cases = bench.all_cases(args)
        if cases is None:
            return 2
        sizes, ms, precs = cases
        if not args.json:
            print(bench.all_preamble(args.arch))
            print(bench.table_header())
        for r in bench.run_all(sizes, ms, precs, args.arch, target_s=args.target_s):
            print(json.dumps(r) if args.json else bench.table_row(r), flush=True)
            if not args.json:
                for k, why in (r.get("notes") or {}).items():
                    print(f"{'':>10}   {k}: {why}")
        return 0
    bench.fresh_runtime(args.arch, args.precision or "f64")
    if args.contact:
        rows = bench.contact_cost()
        print(json.dumps(rows) if args.json else bench.format_contact(rows))
        return 0
    r = bench.run(steps=args.steps, with_algorithm1=not args.no_algorithm1)
    print(json.dumps(r) if args.json else bench.format_table(r))
    return 0


def _load_scene(args):
    """``(file, validated scene)`` of the scene argument with its ``--set`` and ``--t-end``."""
    from . import registry

    return registry.load(
        args.scene,
        args.set or (),
        t_end=args.t_end,
        frames=getattr(args, "frames", None),
        frame_every=getattr(args, "frame_every", None),
    )


def _warn_scene(spec):
    """Print the warnings of a valid scene that may not mean what it says, and the notes of
    what the build decided (a pre-crack through a row of particles), to stderr."""
    from .specimen import scene_warnings

    for w in scene_warnings(spec):
        print(f"warning: {w}", file=sys.stderr)
    for r in spec.precracks:
        if r["note"]:
            print(f"note: {r['note']}", file=sys.stderr)


def _remove_if_empty(d):
    try:
        d.rmdir()
    except OSError:
        pass


def _start_backend(args, arch, precision) -> None:
    """Start Taichi on ``arch`` and ``precision`` and say which back end started (``scene``
    and ``resume``)."""
    from . import backend, init

    init(arch, precision)
    backend.report(args.quiet)


def _runner(args, scene, run_dir, spec, dt, dt_stable, renderer, arch, precision, checkpoint_every):
    """The Runner of ``scene`` and ``resume``: signals handled, the command's ``--quiet`` and
    ``--keep-checkpoint``."""
    from . import run

    return run.Runner(
        scene,
        run_dir,
        spec=spec,
        dt=dt,
        dt_stable=dt_stable,
        quiet=args.quiet,
        render=renderer,
        arch=arch,
        precision=precision,
        checkpoint_every=checkpoint_every,
        handle_signals=True,
        keep_checkpoint=args.keep_checkpoint,
    )


def _interrupted_before_the_loop(where: str) -> int:
    """Exit 130 for a Ctrl-C before the run loop took over its signals (or a second one);
    ``where``: what holds the last checkpoint."""
    print(f"error: interrupted before the run loop started (or by a second Ctrl-C); {where}", file=sys.stderr)
    return 130


def _scene(args) -> int:
    from . import run, sizing

    path = args.scene
    try:
        path, scene = _load_scene(args)
        if args.dry_run:
            return _dry_run(args, scene)
        spec, dt, dt_stable = run.prepare(scene)
        _warn_scene(spec)
        run_dir = run.make_run_dir(args.out, scene["name"], args.force)
    except InputError as e:
        return report_input_error(e, path)
    try:
        _start_backend(args, args.arch, args.precision)
        from .solver import backend_problem

        problem = backend_problem(spec.material.model)
        if problem:
            print(f"error: {problem}", file=sys.stderr)
            _remove_if_empty(run_dir)
            return 2
        renderer = _make_render_hook(args, scene, spec)
        if not args.quiet:
            print(
                f"{scene['name']}: {spec.n:,} particles, {sizing.bond_count(spec.family.n_bonds)}, dt = {dt:.4g} s "
                f"(stable {dt_stable:.4g} s), t_end = {scene['time']['t_end']:.4g} s -> {run_dir}"
            )
        r = _runner(
            args, scene, run_dir, spec, dt, dt_stable, renderer, args.arch, args.precision, args.checkpoint_every
        )
        s = r.run()
    except KeyboardInterrupt:
        return _interrupted_before_the_loop(f"{run_dir} holds the last checkpoint written, if any.")
    return _finish_run(args, r, s, renderer)


def _dry_run(args, scene) -> int:
    """``scene --dry-run``: the size estimate, the time step, the number of steps and the wall
    time from a short timed probe of the step; writes nothing. Exit 0, or 2 (via InputError)
    when the scene does not fit the machine."""
    import time

    from . import init, run, sizing
    from .simulation import is_adr

    est = sizing.check(scene, args.precision)
    avail = sizing.mem_available()
    print(f"{scene['name']}: estimated {sizing.describe(est)}")
    if avail is not None:
        print(f"  available memory {sizing.human(avail)}; the build peaks at about {sizing.human(est['bytes_build'])}")
    spec, dt, dt_stable = run.prepare(scene)
    _warn_scene(spec)
    t_end = float(scene["time"]["t_end"])
    n_steps = max(1, math.ceil(t_end / dt - 1e-9))
    adr = is_adr(scene)
    print(
        f"  built: {spec.n:,} particles, {sizing.bond_count(spec.family.n_bonds)}; "
        + (f"ADR, {n_steps} fictitious steps" if adr else f"dt = {dt:.4g} s (stable {dt_stable:.4g} s)")
        + f", t_end = {t_end:.4g} s, {n_steps:,} steps"
    )
    init(args.arch, args.precision)
    import taichi as ti

    from . import backend
    from .solver import Solver, backend_problem

    backend.report()
    problem = backend_problem(spec.material.model)
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 2
    solver = Solver(spec, dt)
    step = solver.adr_step if adr else solver.step
    t0 = time.perf_counter()
    step(3)  # compiles the step's kernels (the fused step, its end and the buffer copy)
    ti.sync()
    compile_s = time.perf_counter() - t0
    k, wall, m = 0, 0.0, 2
    while wall < 1.0 and k < 10_000:  # about a second of steps, in growing calls
        t0 = time.perf_counter()
        step(m)
        ti.sync()  # a GPU back end returns before its kernels finish: time them, not their launch
        wall += time.perf_counter() - t0
        k += m
        m *= 2
    per_step = wall / k
    dev = (backend.LAST or {}).get("device")
    print(
        f"  probe on {backend.current_arch()}{f' ({dev})' if dev else ''}: "
        f"{per_step * 1e3:.3g} ms per step ({k} steps, compile {compile_s:.1f} s); "
        f"estimated wall time {n_steps * per_step:.3g} s for the steps (frames, history and analysis extra). "
        "Nothing was written."
    )
    return 0


def _finish_run(args, r, s, renderer) -> int:
    """After Runner.run: GIFs, the summary line, the exit status (0 ok, 3 diverged,
    130/143 interrupted by SIGINT/SIGTERM)."""
    from . import run

    if renderer is not None and hasattr(renderer, "finish") and s["status"] != "interrupted":
        renderer.finish(r)
    if not args.quiet:
        _print_summary(s)
    if s["status"] == "interrupted":
        print(
            f"interrupted by {s['signal']} at t = {s['t_end']:.6g} s ({s['n_steps']} steps): the full state "
            f"is in {r.checkpoint_path}\nresume with: {s['resume_command']}",
            file=sys.stderr,
        )
        return run.EXIT_SIGNAL.get(r.signal_received, 130)
    if s["status"] != "ok":
        print(f"error: {s.get('message', 'the run failed')}", file=sys.stderr)
        return 3
    return 0


def _resume(args) -> int:
    """Continue an interrupted run from RUN_DIR/checkpoint.npz to t_end."""
    from pathlib import Path

    from . import checkpoint as ckpt
    from . import run, schema

    run_dir = Path(args.run_dir)
    cfg = run_dir / "config.yaml"
    cp = run_dir / ckpt.NAME
    if not cfg.is_file():
        print(
            f"error: {run_dir}: not a run folder (no config.yaml). Fix: give the folder a `scene` run wrote.",
            file=sys.stderr,
        )
        return 2
    try:
        scene = schema.load(cfg)
        summ = run_dir / "summary.json"
        if summ.is_file():
            try:
                prev = json.loads(summ.read_text()).get("status")
            except ValueError:
                prev = None
            if prev in ("ok", "energy_error"):
                raise ckpt.CheckpointError(
                    f"{run_dir}: the run is complete (summary.json status {prev}); nothing to resume."
                )
        arrays, meta = ckpt.read(cp, scene=scene)
        if meta.get("reason") == "diverged":
            raise ckpt.CheckpointError(
                f"{cp}: the checkpoint holds the state of a run that diverged; resuming "
                "it would diverge again. Fix the scene (see summary.json's message) and "
                "run it again with `scene`."
            )
        spec, dt, dt_stable = run.prepare(scene)
        if float(arrays["solver.dt"]) != dt:
            raise ckpt.CheckpointError(
                f"{cp}: the checkpoint's dt = {float(arrays['solver.dt'])!r} s differs "
                f"from the dt = {dt!r} s of {cfg}; refusing to load it."
            )
        run.check_history(run_dir / "history.csv", int(meta["history_bytes"]), int(meta["rows_written"]))
    except ckpt.CheckpointError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except InputError as e:
        return report_input_error(e, cfg)
    arch = args.arch or meta["arch"]
    precision = meta["precision"]
    every = meta.get("checkpoint_every")
    try:
        _start_backend(args, arch, precision)
        renderer = _make_render_hook(args, scene, spec)
        if not args.no_render:
            _resume_frames(renderer, run_dir, int(meta["frame"]))
        if not args.quiet:
            print(
                f"{scene['name']}: resuming {run_dir} at t = {meta['t']:.6g} s (step {meta['step']}, checkpoint "
                f"written {meta['reason']}), t_end = {scene['time']['t_end']:.4g} s"
            )
        r = _runner(
            args, scene, run_dir, spec, dt, dt_stable, renderer, arch, precision, tuple(every) if every else None
        )
        s = r.run(resume=(arrays, meta))
    except ckpt.CheckpointError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return _interrupted_before_the_loop(f"{cp} is the last checkpoint written.")
    return _finish_run(args, r, s, renderer)


def _resume_frames(fw, run_dir, n_frames):
    """Give a resumed run's frame writer the frames 0..n_frames-1 of the first part (drawn
    again from states/ where a PNG is missing), so that its GIF covers the whole run."""
    import numpy as np

    class _Dir:
        dir = run_dir

    for k in range(n_frames):
        pngs = {f: run_dir / "frames" / f"{f}_{k:04d}.png" for f in fw.fields}
        if all(p.is_file() for p in pngs.values()):
            for f, p in pngs.items():
                fw.files[f].append(p)
            continue
        st = run_dir / "states" / f"state_{k:04d}.npz"
        if st.is_file():
            with np.load(st) as d:
                fw(_Dir, k, {n: d[n] for n in d.files})


def _checkpoint_every(text):
    from .checkpoint import parse_every

    try:
        return parse_every(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _print_summary(s):
    def us(v):
        return "-" if v is None else f"{v * 1e6:.1f} us"

    print(
        f"status {s['status']}, {s['n_steps']} steps in {s['wall_time_s']:.1f} s wall; "
        f"t_crack_init {us(s['t_crack_init'])}, max crack speed {s['crack_speed_max']:.0f} m/s, "
        f"t_branch {us(s['t_branch'])}, fragments {s['n_fragments']}"
        + ("" if s["energy_balance_error"] is None else f", energy balance error {s['energy_balance_error']:.2%}")
    )
    if "residual_relative" in s:
        print(
            f"ADR residual force norm {s['residual_force_norm']:.4g} N/m^3 "
            f"({s['residual_relative']:.3g} of the reaction norm)"
        )


def _make_render_hook(args, scene, spec):
    """The run's hook for its saved states: frames (and VTU with --vtu), VTU alone with
    --no-render --vtu (VTU is data, not rendering), or None."""
    from .frames import FrameWriter, VtuWriter

    vtu = getattr(args, "vtu", False)
    if args.no_render:
        return VtuWriter(spec) if vtu else None
    return FrameWriter(scene, spec, renderer=args.renderer, quiet=args.quiet, vtu=vtu)


def _render(args) -> int:
    """Re-render a run folder's saved states with other fields or settings."""
    from pathlib import Path

    from . import init, schema
    from .frames import FrameWriter, load_states
    from .specimen import build_specimen

    run_dir = Path(args.run_dir)
    cfg = run_dir / "config.yaml"
    if not cfg.is_file() or not (run_dir / "states").is_dir():
        print(
            f"error: {run_dir}: not a run folder (needs config.yaml and states/). Fix: give the folder "
            "a `scene` run wrote.",
            file=sys.stderr,
        )
        return 2
    scene = schema.load(cfg)
    states = load_states(run_dir)
    if not states:
        print(f"error: {run_dir}/states: no saved states to render", file=sys.stderr)
        return 2
    spec = build_specimen(scene)
    init(args.arch, "f64")
    out = Path(args.out) if args.out else run_dir / "render"
    if out.exists() and any(out.iterdir()) and not args.force:
        print(f"error: {out}: exists and is not empty. Fix: choose another --out or add --force.", file=sys.stderr)
        return 2
    size = tuple(int(v) for v in args.size.lower().split("x")) if args.size else None
    fw = FrameWriter(
        scene,
        spec,
        renderer=args.renderer,
        quiet=args.quiet,
        size=size,
        fields=args.field or None,
        magnification=args.magnification,
        out_dir=out,
        vtu=args.vtu,
    )
    for k, (_, st) in enumerate(states):
        fw(None, k, st)
    for p in fw.finish():
        if not args.quiet:
            print(f"wrote {p}")
    if not args.quiet:
        print(f"wrote {len(states)} frames per field into {out / 'frames'}")
    from .plots import write_run_plots

    for p in write_run_plots(run_dir, out / "plots"):
        if not args.quiet:
            print(f"wrote {p}")
    return 0


def _list(args) -> int:
    from . import registry

    rows = registry.describe()
    w = max((len(n) for n, _ in rows), default=4)
    for name, desc in rows:
        print(f"{name:<{w}}  {desc}")
    return 0


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        v = -1
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: give a whole number >= 0 (0: no frames)")
    return v


def _quantity(unit: str, **bounds):
    """An argparse type: a number in ``unit`` (SI) or a string with a unit, read as scene files
    are (``"3.2 GPa"``, ``"50 us"``; :class:`cbpd_taichi.schema.Num`), within ``bounds``
    (``gt``, ``ge``, ``lt``, ``le``)."""
    from .schema import Context, Num, SceneFileError

    num = Num(unit, **bounds)

    def parse(text: str) -> float:
        try:
            return num.check(text, "value", Context("option"))
        except SceneFileError as e:
            raise argparse.ArgumentTypeError(f"{e.problem}" + (f". Fix: {e.fix}" if e.fix else "")) from None

    parse.__name__ = f"number [{unit}]"  # argparse names the type in its message
    return parse


_positive_float = _quantity("s", gt=0)  # seconds: a number or e.g. "1 us"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m cbpd_taichi", description="Conjugated-bond peridynamics (Zhou et al. 2017) in Taichi"
    )
    p.add_argument("--verbose", action="store_true", help="show Taichi's banner and its log (any position on the line)")
    sub = p.add_subparsers(dest="command", required=True)

    c = sub.add_parser(
        "calibrate",
        help="micro-constants, stable nu range and effective constants on a lattice",
        description="Calibrate a material on a lattice: from a scene (calibrate SCENE, its values with "
        "any option given and --set over them) or from the options (E, nu, dx required; the rest "
        "default, and the output says which did). Values take units as scene files do: --E '3.2 GPa'.",
    )
    c.add_argument("scene", nargs="?", default=None, help="a scene name (see `list`) or a YAML file")
    c.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="with SCENE: override a scene value")
    c.add_argument(
        "--E", type=_quantity("Pa", gt=0), default=None, help="Young's modulus [Pa], e.g. 3.2e9 or '3.2 GPa'"
    )
    c.add_argument("--nu", type=_quantity("1", gt=-1, lt=0.5), default=None, help="Poisson's ratio [-]")
    c.add_argument("--rho", type=_quantity("kg/m^3", gt=0), default=None, help="density [kg/m^3] (default 2400)")
    c.add_argument(
        "--G_c",
        "--G-c",
        "--Gc",
        dest="G_c",
        type=_quantity("J/m^2", gt=0),
        default=None,
        help="critical energy release rate [J/m^2] (default 1)",
    )
    c.add_argument(
        "--K_Ic",
        "--K-Ic",
        dest="K_Ic",
        type=_quantity("Pa m^0.5", gt=0),
        default=None,
        help="or the toughness K_Ic [Pa m^0.5]",
    )
    c.add_argument("--dx", type=_quantity("m", gt=0), default=None, help="lattice spacing [m], e.g. '0.5 mm'")
    c.add_argument(
        "--m", type=_quantity("1", ge=1, le=12), default=None, help="horizon in spacings, delta = m dx (default 3)"
    )
    c.add_argument(
        "--thickness",
        "--h",
        dest="thickness",
        type=_quantity("m", gt=0),
        default=None,
        help="thickness [m] (default dx)",
    )
    c.add_argument("--lattice", choices=LATTICES, default=None, help=f"default {LATTICES[0]}")
    c.add_argument("--family", choices=FAMILY_RULES, default=None, help=f"default {FAMILY_RULES[0]}")
    c.add_argument("--plane", choices=PLANES, default=None, help=f"default {PLANES[0]}")
    c.add_argument("--calibration", choices=CALIBRATIONS, default=None, help=f"default {CALIBRATIONS[0]}")
    c.add_argument("--model", choices=models.scene_names(), default=None, help=f"default {models.DEFAULT}")
    c.add_argument(
        "--pair-term",
        choices=PAIR_TERMS,
        default=None,
        help="bond-pair term: auto (rotation form where k_t >= 0, stretch form where k_t < 0, "
        "stable for every nu) or the paper's rotation form",
    )
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=_calibrate)

    s = sub.add_parser("scene", help="run a registered scene or a YAML file into a run folder")
    s.add_argument("scene", help="scene name (see `list`) or path to a YAML file")
    s.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a scene value (repeatable)")
    s.add_argument("--arch", default=ARCHS[0], choices=ARCHS)
    s.add_argument("--precision", default=PRECISIONS[0], choices=PRECISIONS)
    s.add_argument("--out", default=None, help="run folder (default out/<scene>-<timestamp>)")
    s.add_argument("--force", action="store_true", help="allow a non-empty --out folder")
    s.add_argument(
        "--t-end",
        type=_positive_float,
        default=None,
        help="simulated end time [s] or with a unit, e.g. '50 us' (overrides time.t_end; an ADR "
        "scene keeps its fictitious step and runs the steps to it)",
    )
    s.add_argument(
        "--dry-run",
        action="store_true",
        help="print the size estimate, time step, step count and a timed probe's wall-time estimate; write nothing",
    )
    fr = s.add_mutually_exclusive_group()
    fr.add_argument(
        "--frames",
        type=_nonneg_int,
        default=None,
        metavar="N",
        help="N frames per field, evenly from t = 0 to t_end, both counted (1: the last state only; "
        "overrides output.frames)",
    )
    fr.add_argument(
        "--frame-every",
        type=_positive_float,
        default=None,
        metavar="S",
        help="a frame every S seconds of simulated time, or with a unit, e.g. '5 us' (overrides output.frame_every)",
    )
    s.add_argument("--no-render", action="store_true", help="write no frames or GIF (--vtu still writes VTU)")
    s.add_argument(
        "--vtu",
        action="store_true",
        help="also write vtu/state_NNNN.vtu for ParaView at the frame times, also with --no-render (needs meshio)",
    )
    s.add_argument(
        "--renderer",
        default=RENDERERS[0],
        choices=RENDERERS,
        help="frame renderer: GGUI offscreen (needs Vulkan) or the pure-Taichi rasteriser",
    )
    s.add_argument("--quiet", action="store_true", help="no progress bar or summary line")
    s.add_argument(
        "--checkpoint-every",
        type=_checkpoint_every,
        default=None,
        metavar="X",
        help="write RUN_DIR/checkpoint.npz (full state, atomically) every X simulated seconds "
        "(a number, e.g. 5e-5, or with a unit, e.g. '50us') or every N steps (written e.g. "
        "500steps). A checkpoint is also written on Ctrl-C/SIGTERM (exit 130/143) and on "
        "divergence (exit 3); continue with `resume RUN_DIR`. A run that completes removes it",
    )
    s.add_argument(
        "--keep-checkpoint",
        action="store_true",
        help="keep RUN_DIR/checkpoint.npz after the run completes (the last one written; by default "
        "a completed run removes it, there being nothing to resume)",
    )
    s.set_defaults(func=_scene)

    rs = sub.add_parser(
        "resume",
        help="continue an interrupted run from RUN_DIR/checkpoint.npz to t_end",
        description="Continue an interrupted run from RUN_DIR/checkpoint.npz (written on Ctrl-C, "
        "SIGTERM or every --checkpoint-every) to t_end, as the uninterrupted run would "
        "have (bitwise on CPU f64). The checkpoint is verified first (checksum, format "
        "version, scene and config hash against RUN_DIR/config.yaml); a bad one is "
        "refused with exit status 2 and nothing is changed.",
    )
    rs.add_argument("run_dir", help="a run folder written by `scene` (config.yaml, checkpoint.npz, history.csv)")
    rs.add_argument(
        "--arch",
        default=None,
        choices=ARCHS,
        help="back end (default: the checkpoint's); the precision is always the checkpoint's",
    )
    rs.add_argument("--no-render", action="store_true", help="write no frames or GIF (--vtu still writes VTU)")
    rs.add_argument("--vtu", action="store_true", help="also write VTU files (needs meshio)")
    rs.add_argument("--renderer", default=RENDERERS[0], choices=RENDERERS)
    rs.add_argument("--quiet", action="store_true", help="no progress bar or summary line")
    rs.add_argument(
        "--keep-checkpoint",
        action="store_true",
        help="keep RUN_DIR/checkpoint.npz once the run completes (default: removed, whatever the "
        "first part of the run was given)",
    )
    rs.set_defaults(func=_resume)

    r = sub.add_parser("render", help="re-render the saved states of a run folder")
    r.add_argument("run_dir")
    r.add_argument(
        "--field",
        action="append",
        choices=FIELDS,
        help="field(s) to draw (default: the scene's output.fields)",
    )
    r.add_argument("--magnification", type=float, default=None, help="displacement magnification")
    r.add_argument("--renderer", default=RENDERERS[0], choices=RENDERERS)
    r.add_argument("--size", default=None, help="image size WxH in pixels")
    r.add_argument("--arch", default=ARCHS[0], choices=ARCHS)
    r.add_argument("--out", default=None, help="output folder (default RUN_DIR/render)")
    r.add_argument("--force", action="store_true")
    r.add_argument("--vtu", action="store_true", help="also write VTU files for ParaView (needs meshio)")
    r.add_argument("--quiet", action="store_true")
    r.set_defaults(func=_render)

    from . import view

    view.add_parser(sub)

    from . import sweep

    sweep.add_parser(sub)

    ls = sub.add_parser("list", help="list the registered scenes")
    ls.set_defaults(func=_list)

    b = sub.add_parser("bench", help="time one step of the O(N), Algorithm-1 and bond-based kernels")
    b.add_argument("--arch", default=ARCHS[0], choices=ARCHS)
    b.add_argument(
        "--precision", default=None, choices=PRECISIONS, help="real precision (default f64; with --all: both)"
    )
    b.add_argument(
        "--steps",
        type=int,
        default=25,
        help="timed steps per repeat of the notched-beam case (best of 9 interleaved repeats)",
    )
    b.add_argument("--no-algorithm1", action="store_true", help="skip the slow reference kernel")
    b.add_argument(
        "--contact",
        action="store_true",
        help="the cost of particle contact beside the CBPD step on the Kalthoff-Winkler lattice at dx = 1, "
        "0.5, 0.25 mm (20k, 80k, 320k particles)",
    )
    b.add_argument(
        "--all",
        action="store_true",
        help="square lattices of ~10k, 100k, 1M particles, m = 3 and 6, f64 and f32 "
        "(one line per case; about 9 minutes on a 2-core CPU)",
    )
    b.add_argument("--sizes", default=None, help="with --all: subset of 10k,100k,1M")
    b.add_argument("--m", default=None, help="with --all: subset of the horizons, e.g. 3 or 3,6")
    b.add_argument(
        "--target-s",
        type=float,
        default=0.15,
        help="with --all: seconds per timed repeat (sets the step count; at least 1 step)",
    )
    b.add_argument("--json", action="store_true", help="JSON (with --all: one object per line per case)")
    b.set_defaults(func=_bench)
    return p


def main(argv=None) -> int:
    import os

    argv = list(sys.argv[1:] if argv is None else argv)
    # --verbose anywhere on the line: Taichi's banner and log; without it they are silent
    verbose = "--verbose" in argv
    argv = [a for a in argv if a != "--verbose"]
    if verbose:
        os.environ["CBPD_VERBOSE"] = "1"  # read by init(), also in sweep workers
        os.environ["ENABLE_TAICHI_HEADER_PRINT"] = "1"
    else:
        os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")  # Taichi's import banner
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
