"""f32 vs f64 accuracy of a scene run (default: the notched beam to 540 us).

Runs ``python -m cbpd_taichi scene SCENE --precision P --no-render --quiet --out DIR/P``
for P = f64 and f32 in separate subprocesses, then compares

* the final displacement field u (last ``states/state_*.npz``): relative L2
  difference ||u_f32 - u_f64|| / ||u_f64||;
* the crack initiation time (``summary.json`` t_crack_init): difference [s] and
  relative to the f64 value;
* energies, broken-bond fraction and final crack length (for information).

Exit status 0 when both headline figures are within ``--tol`` (default 1 %), 1 when
not, 2 when a run failed. ``--package-root`` runs another checkout of the package
(e.g. a copy with a patched solver) so a fix can be checked without touching this one.

    python tools/f32_accuracy.py                    # notched beam, ~2 x 40 s on a 2-core CPU
    python tools/f32_accuracy.py --json --out /tmp/acc --set time.t_end=300e-6
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def run_scene(scene: str, precision: str, out: Path, root: Path, sets: list[str], arch: str) -> dict:
    """Run one precision in a subprocess; returns summary, last state and wall time."""
    out.mkdir(parents=True, exist_ok=True)
    cmd = [
        sys.executable,
        "-m",
        "cbpd_taichi",
        "scene",
        scene,
        "--precision",
        precision,
        "--arch",
        arch,
        "--no-render",
        "--quiet",
        "--force",
        "--out",
        str(out),
    ]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    with open(out.parent / f"{precision}.log", "w") as log:
        proc = subprocess.run(cmd, cwd=root, stdout=log, stderr=subprocess.STDOUT)
    res = load_run(out, precision)
    res.update(returncode=proc.returncode, wall_s=time.perf_counter() - t0, log=str(out.parent / f"{precision}.log"))
    return res


def load_run(out: Path, precision: str) -> dict:
    """Summary and last saved state of a finished run folder."""
    res = {"precision": precision, "returncode": 0, "wall_s": None, "dir": str(out), "log": None}
    summ = out / "summary.json"
    if summ.is_file():
        res["summary"] = json.loads(summ.read_text())
    states = sorted((out / "states").glob("state_*.npz"))
    if states:
        with np.load(states[-1]) as z:
            res["u"] = np.asarray(z["u"], np.float64)
            res["t_state"] = float(z["t"])
            res["damage"] = np.asarray(z["damage"], np.float64)
        res["state_file"] = str(states[-1])
        res["states"] = states
    return res


def _state(path: Path):
    with np.load(path) as z:
        return float(z["t"]), np.asarray(z["u"], np.float64)


def before_crack(r64: dict, r32: dict, t_init) -> dict | None:
    """Relative L2 difference of u at the last saved state before the crack starts
    in either run (the elastic part of the run, free of the crack path's sensitivity)."""
    if t_init is None or not r64.get("states") or not r32.get("states"):
        return None
    best = None
    for a, b in zip(r64["states"], r32["states"], strict=False):
        ta, ua = _state(a)
        tb, ub = _state(b)
        if ta != tb or ta >= t_init or not np.any(ua):
            continue
        best = {"t": ta, "u_rel_l2": float(np.linalg.norm(ub - ua) / np.linalg.norm(ua))}
    return best


def _rel(a, b):
    if a is None or b is None:
        return None
    return abs(a - b) / abs(b) if b else (0.0 if a == b else math.inf)


def compare(r64: dict, r32: dict) -> dict:
    out = {"ok_runs": True}
    for r in (r64, r32):
        if r["returncode"] != 0 or "summary" not in r or "u" not in r:
            out["ok_runs"] = False
            out.setdefault("failed", []).append(
                {
                    "precision": r["precision"],
                    "returncode": r["returncode"],
                    "status": r.get("summary", {}).get("status"),
                    "message": r.get("summary", {}).get("message"),
                    "log": r["log"],
                }
            )
    if not out["ok_runs"]:
        return out
    s64, s32 = r64["summary"], r32["summary"]
    u64, u32 = r64["u"], r32["u"]
    out["u_rel_l2"] = float(np.linalg.norm(u32 - u64) / np.linalg.norm(u64))
    out["u_rel_max"] = float(np.abs(u32 - u64).max() / np.abs(u64).max())
    out["damage_l1_mean"] = float(np.abs(r32["damage"] - r64["damage"]).mean())
    # the same, over the particles intact (damage < 0.35) in both runs: without the crack faces
    intact = (r32["damage"] < 0.35) & (r64["damage"] < 0.35)
    out["u_rel_l2_intact"] = float(np.linalg.norm((u32 - u64)[intact]) / np.linalg.norm(u64[intact]))
    t64, t32 = s64.get("t_crack_init"), s32.get("t_crack_init")
    starts = [t for t in (t64, t32) if t is not None]
    out["before_crack"] = before_crack(r64, r32, min(starts) if starts else math.inf)
    out["t_crack_init"] = {
        "f64": t64,
        "f32": t32,
        "diff_s": None if None in (t64, t32) else t32 - t64,
        "rel": _rel(t32, t64),
    }
    for key in ("crack_speed_max", "crack_length_final", "broken_bond_fraction", "energy_balance_error", "n_steps"):
        out[key] = {"f64": s64.get(key), "f32": s32.get(key), "rel": _rel(s32.get(key), s64.get(key))}
    out["energy"] = {
        k: {"f64": s64["energy"][k], "f32": s32["energy"][k], "rel": _rel(s32["energy"][k], s64["energy"][k])}
        for k in s64["energy"]
    }
    out["wall_s"] = {"f64": r64["wall_s"], "f32": r32["wall_s"]}  # None for a reused run
    out["solver_wall_s"] = {"f64": s64["wall_time_s"], "f32": s32["wall_time_s"]}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", default="notched_beam", help="scene name or YAML path (default notched_beam)")
    p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="scene override")
    p.add_argument("--arch", default="cpu")
    p.add_argument("--out", default=None, help="folder for the two runs (default: a temporary folder)")
    p.add_argument("--tol", type=float, default=0.01, help="relative tolerance of both figures (default 0.01)")
    p.add_argument("--package-root", default=str(ROOT), help="checkout whose cbpd_taichi is run (default this one)")
    p.add_argument(
        "--reference",
        default=None,
        metavar="RUN_DIR",
        help="reuse this finished f64 run folder instead of running f64 again",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args(argv)

    base = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="f32_accuracy_"))
    root = Path(args.package_root).resolve()
    runs = {}
    if args.reference:
        runs["f64"] = load_run(Path(args.reference), "f64")
    for prec in ("f64", "f32"):
        if prec not in runs:
            runs[prec] = run_scene(args.scene, prec, base / prec, root, args.set, args.arch)
    c = compare(runs["f64"], runs["f32"])
    c["scene"], c["out"], c["tol"], c["package_root"] = args.scene, str(base), args.tol, str(root)
    if not c["ok_runs"]:
        print(json.dumps(c) if args.json else f"a run failed: {json.dumps(c['failed'], indent=2)}")
        return 2
    t = c["t_crack_init"]
    within = c["u_rel_l2"] <= args.tol and t["rel"] is not None and t["rel"] <= args.tol
    if t["f64"] is None and t["f32"] is None:
        within = c["u_rel_l2"] <= args.tol  # no crack in either run: only the field is compared
    c["within_tol"] = bool(within)
    if args.json:
        print(json.dumps(c))
    else:
        us = lambda v: "-" if v is None else f"{v * 1e6:.2f} us"  # noqa: E731
        print(f"{args.scene}: f64 vs f32 ({base})")
        print(
            f"  final displacement: relative L2 difference {c['u_rel_l2']:.3e} "
            f"(max-norm {c['u_rel_max']:.3e}; intact particles only {c['u_rel_l2_intact']:.3e}); "
            f"mean |damage difference| {c['damage_l1_mean']:.3e}"
        )
        bc = c["before_crack"]
        if bc:
            print(
                f"  displacement before the crack (t = {bc['t'] * 1e6:.1f} us): relative L2 difference "
                f"{bc['u_rel_l2']:.3e}"
            )
        rel = "-" if t["rel"] is None else f"{t['rel']:.2%}"
        print(f"  crack initiation: f64 {us(t['f64'])}, f32 {us(t['f32'])}, difference {us(t['diff_s'])} ({rel})")
        for k in ("crack_speed_max", "crack_length_final", "broken_bond_fraction", "energy_balance_error"):
            v = c[k]
            print(f"  {k}: f64 {v['f64']:.6g}, f32 {v['f32']:.6g}")
        for k, v in c["energy"].items():
            print(f"  energy {k}: f64 {v['f64']:.6g} J, f32 {v['f32']:.6g} J ({v['rel']:.2%})")
        w = c["solver_wall_s"]
        print(f"  solver wall time (summary.json): f64 {w['f64']:.1f} s, f32 {w['f32']:.1f} s")
        print(f"  within {args.tol:.0%}: {'yes' if within else 'NO'}")
    return 0 if within else 1


if __name__ == "__main__":
    sys.exit(main())
