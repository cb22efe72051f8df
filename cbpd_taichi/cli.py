"""Command line: ``python -m cbpd_taichi <command> ...``."""

from __future__ import annotations

import argparse
import json
import sys


def _calibrate(args) -> int:
    from .material import Material, MaterialError

    try:
        m = Material(E=args.E, nu=args.nu, rho=args.rho, G_c=args.Gc, thickness=args.h or args.dx,
                     delta=args.m * args.dx, dx=args.dx, lattice=args.lattice, family_rule=args.family,
                     plane=args.plane, calibration=args.calibration, model=args.model)
        eff = m.effective()
        limit = m.nu_stable_max() if m.model == "cbpd" else None
    except MaterialError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = {
        "c_n": m.c_n, "k_t": m.k_t, "w_c": m.w_c, "G_c": m.Gc,
        "nu_stable_min": -1.0, "nu_stable_max": limit,
        "E_eff": eff["E_eff"], "nu_eff": eff["nu_eff"], "shear_anisotropy": eff["shear_anisotropy"],
        "C11": eff["C11"], "C12": eff["C12"], "C44": eff["C44"],
        "dt_stable": m.stable_dt(), "dt_bloch": m.bloch_dt(),
        "units": {"c_n": "J/m^7", "k_t": "J/m^9", "w_c": "J/m^6", "G_c": "J/m^2", "E_eff": "Pa",
                  "C11": "Pa", "C12": "Pa", "C44": "Pa", "dt_stable": "s", "dt_bloch": "s"},
        "input": {"E": args.E, "nu": args.nu, "rho": args.rho, "G_c": args.Gc, "dx": args.dx, "m": args.m,
                  "lattice": args.lattice, "family": args.family, "plane": args.plane,
                  "calibration": args.calibration, "thickness": args.h or args.dx},
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"{m.model} material, plane {m.plane}, {m.lattice} lattice dx = {m.dx:g} m, m = {args.m:g} "
          f"(delta = {m.delta:g} m), family {m.family_rule}, {m.calibration} calibration")
    print(f"  c_n = {m.c_n:.6g} J/m^7   k_t = {m.k_t:.6g} J/m^9   w_c = {m.w_c:.6g} J/m^6")
    if limit is not None:
        print(f"  stable Poisson's ratio on this lattice: -1 < nu <= {limit:.4f}")
    print(f"  measured on the lattice: E_eff = {eff['E_eff']:.6g} Pa ({eff['E_eff'] / m.E:.4f} E), "
          f"nu_eff = {eff['nu_eff']:.4f}, C44/((C11-C12)/2) = {eff['shear_anisotropy']:.4f}")
    print(f"  stable time step (Eq. 47 with bond-pair term) {out['dt_stable']:.4g} s "
          f"(exact periodic-lattice limit {out['dt_bloch']:.4g} s)")
    return 0


def _bench(args) -> int:
    from . import bench, init

    init(args.arch, args.precision)
    r = bench.run(steps=args.steps, with_algorithm1=not args.no_algorithm1)
    print(json.dumps(r) if args.json else bench.format_table(r))
    return 0


def _load_scene(args):
    """Resolve, override and validate a scene; exit status 2 with the message on error."""
    import yaml

    from . import registry, schema

    path = registry.resolve(args.scene)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise schema.SceneFileError(path, "(yaml)", f"not valid YAML: {e}", "fix the syntax at the line shown.") \
            from None
    if not isinstance(raw, dict):
        raise schema.SceneFileError(path, "(top level)", "the file is not a YAML mapping",
                                    "start from an example in scenes/.")
    sets = list(args.set or [])
    if args.t_end is not None:
        sets.append(f"time.t_end={args.t_end}")
    raw = schema.apply_overrides(raw, sets, path)
    return path, schema.validate(raw, f"{path}" + (" (with --set overrides)" if sets else ""))


def _scene(args) -> int:
    from . import init, run
    from .material import MaterialError
    from .model import SceneError
    from .schema import SceneFileError

    try:
        path, scene = _load_scene(args)
        spec, dt, dt_stable = run.prepare(scene)
        run_dir = run.make_run_dir(args.out, scene["name"], args.force)
    except (SceneFileError, run.RunError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (SceneError, MaterialError) as e:
        key = getattr(e, "key", None) or "(scene)"
        print(f"error: {path}: {key}: {e}", file=sys.stderr)
        return 2
    init(args.arch, args.precision)
    renderer = None
    if not args.no_render:
        renderer = _make_render_hook(args, scene, spec)
    if not args.quiet:
        print(f"{scene['name']}: {spec.n} particles, {spec.family.n_bonds // 2} bonds, dt = {dt:.4g} s "
              f"(stable {dt_stable:.4g} s), t_end = {scene['time']['t_end']:.4g} s -> {run_dir}")
    r = run.Runner(scene, run_dir, spec=spec, dt=dt, dt_stable=dt_stable, quiet=args.quiet, render=renderer,
                   arch=args.arch, precision=args.precision)
    s = r.run()
    if renderer is not None and hasattr(renderer, "finish"):
        renderer.finish(r)
    if not args.quiet:
        _print_summary(s)
    if s["status"] != "ok":
        print(f"error: {s.get('message', 'the run failed')}", file=sys.stderr)
        return 3
    return 0


def _print_summary(s):
    def us(v):
        return "-" if v is None else f"{v * 1e6:.1f} us"

    print(f"status {s['status']}, {s['n_steps']} steps in {s['wall_time_s']:.1f} s wall; "
          f"t_crack_init {us(s['t_crack_init'])}, max crack speed {s['crack_speed_max']:.0f} m/s, "
          f"t_branch {us(s['t_branch'])}, fragments {s['n_fragments']}"
          + ("" if s["energy_balance_error"] is None else f", energy balance error {s['energy_balance_error']:.2%}"))
    if "residual_relative" in s:
        print(f"ADR residual force norm {s['residual_force_norm']:.4g} N/m^3 "
              f"({s['residual_relative']:.3g} of the reaction norm)")


def _make_render_hook(args, scene, spec):
    from .frames import FrameWriter

    return FrameWriter(scene, spec, renderer=args.renderer, quiet=args.quiet)


def _render(args) -> int:
    """Re-render a run folder's saved states with other fields or settings."""
    from pathlib import Path

    import yaml

    from . import init, schema
    from .frames import FrameWriter, load_states
    from .model import build_specimen

    run_dir = Path(args.run_dir)
    cfg = run_dir / "config.yaml"
    if not cfg.is_file() or not (run_dir / "states").is_dir():
        print(f"error: {run_dir}: not a run folder (needs config.yaml and states/). Fix: give the folder "
              "a `scene` run wrote.", file=sys.stderr)
        return 2
    scene = schema.validate(yaml.safe_load(cfg.read_text()), cfg)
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
    fw = FrameWriter(scene, spec, renderer=args.renderer, quiet=args.quiet, size=size,
                     fields=args.field or None, magnification=args.magnification, out_dir=out)
    for k, (_, st) in enumerate(states):
        fw(None, k, st)
    for p in fw.finish():
        if not args.quiet:
            print(f"wrote {p}")
    if not args.quiet:
        print(f"wrote {len(states)} frames per field into {out}")
    return 0


def _list(args) -> int:
    from . import registry

    rows = registry.describe()
    w = max((len(n) for n, _ in rows), default=4)
    for name, desc in rows:
        print(f"{name:<{w}}  {desc}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cbpd_taichi",
                                description="Conjugated-bond peridynamics (Zhou et al. 2017) in Taichi")
    sub = p.add_subparsers(dest="command", required=True)

    c = sub.add_parser("calibrate", help="micro-constants, stable nu range and effective constants on a lattice")
    c.add_argument("--E", type=float, required=True, help="Young's modulus [Pa]")
    c.add_argument("--nu", type=float, required=True, help="Poisson's ratio [-]")
    c.add_argument("--rho", type=float, default=2400.0, help="density [kg/m^3]")
    c.add_argument("--Gc", type=float, default=1.0, help="critical energy release rate [J/m^2]")
    c.add_argument("--dx", type=float, required=True, help="lattice spacing [m]")
    c.add_argument("--m", type=float, default=3.0, help="horizon in spacings, delta = m dx")
    c.add_argument("--h", type=float, default=None, help="thickness [m] (default dx)")
    c.add_argument("--lattice", choices=["square", "hex"], default="square")
    c.add_argument("--family", choices=["partial_area", "lt", "le"], default="partial_area")
    c.add_argument("--plane", choices=["strain", "stress"], default="strain")
    c.add_argument("--calibration", choices=["lattice", "continuum"], default="lattice")
    c.add_argument("--model", choices=["cbpd", "bond_based"], default="cbpd")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=_calibrate)

    s = sub.add_parser("scene", help="run a registered scene or a YAML file into a run folder")
    s.add_argument("scene", help="scene name (see `list`) or path to a YAML file")
    s.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a scene value (repeatable)")
    s.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    s.add_argument("--precision", default="f64", choices=["f64", "f32"])
    s.add_argument("--out", default=None, help="run folder (default out/<scene>-<timestamp>)")
    s.add_argument("--force", action="store_true", help="allow a non-empty --out folder")
    s.add_argument("--t-end", type=float, default=None, help="simulated end time [s] (overrides time.t_end)")
    s.add_argument("--no-render", action="store_true", help="write no frames or GIF")
    s.add_argument("--renderer", default="auto", choices=["auto", "ggui", "raster"],
                   help="frame renderer: GGUI offscreen (needs Vulkan) or the pure-Taichi rasteriser")
    s.add_argument("--quiet", action="store_true", help="no progress bar or summary line")
    s.set_defaults(func=_scene)

    r = sub.add_parser("render", help="re-render the saved states of a run folder")
    r.add_argument("run_dir")
    r.add_argument("--field", action="append", choices=["damage", "energy", "displacement", "ux", "uy", "velocity"],
                   help="field(s) to draw (default: the scene's output.fields)")
    r.add_argument("--magnification", type=float, default=None, help="displacement magnification")
    r.add_argument("--renderer", default="auto", choices=["auto", "ggui", "raster"])
    r.add_argument("--size", default=None, help="image size WxH in pixels")
    r.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    r.add_argument("--out", default=None, help="output folder (default RUN_DIR/render)")
    r.add_argument("--force", action="store_true")
    r.add_argument("--quiet", action="store_true")
    r.set_defaults(func=_render)

    ls = sub.add_parser("list", help="list the registered scenes")
    ls.set_defaults(func=_list)

    b = sub.add_parser("bench", help="time one step of the O(N), Algorithm-1 and bond-based kernels")
    b.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    b.add_argument("--precision", default="f64", choices=["f64", "f32"])
    b.add_argument("--steps", type=int, default=200)
    b.add_argument("--no-algorithm1", action="store_true", help="skip the slow reference kernel")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=_bench)
    return p


def main(argv=None) -> int:
    from .schema import SceneFileError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except SceneFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
