"""Benchmark: one full time step (forces, failure check, update) on the notched-beam
lattice (228 x 76 particles, dx = 1 mm, m = 3) for the O(N) conjugated-bond kernel,
the paper's Algorithm-1 kernel and standard bond-based PD, in one run."""

from __future__ import annotations

import time

import numpy as np


def beam_scene(nx: int = 228, ny: int = 76, m: float = 3.0, dx: float = 1e-3) -> dict:
    return {
        "name": "bench",
        "geometry": {"shapes": [{"type": "rectangle", "x": [0, nx * dx], "y": [0, ny * dx]}]},
        "lattice": {"type": "square", "dx": dx},
        "horizon": {"m": m},
        "material": {"E": 31.37e9, "nu": 0.2, "rho": 2400.0, "K_Ic": 0.8e6, "plane": "strain",
                     "thickness": dx},
    }


def time_model(spec, model: str, n_steps: int, repeats: int = 3) -> tuple[float, float]:
    """(ms per step, compile+first-step seconds) of ``model`` on ``spec``."""
    import taichi as ti

    from .solver import Solver

    t0 = time.perf_counter()
    s = Solver(spec, 0.5 * spec.material.stable_dt(), model=model)
    rng = np.random.default_rng(0)
    s.set_displacement(1e-7 * rng.standard_normal((spec.n, 2)))
    s.step(1)
    ti.sync()
    compile_s = time.perf_counter() - t0
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        s.step(n_steps)
        ti.sync()
        best = min(best, (time.perf_counter() - t0) / n_steps)
    return 1e3 * best, compile_s


def run(nx=228, ny=76, m=3.0, steps=200, with_algorithm1=True) -> dict:
    import taichi as ti

    from .model import build_specimen

    spec = build_specimen(beam_scene(nx, ny, m))
    out = {"n_particles": spec.n, "n_bonds": spec.family.n_bonds, "m": m,
           "arch": str(ti.lang.impl.current_cfg().arch).split(".")[-1],
           "precision": "f64" if ti.lang.impl.get_runtime().default_fp == ti.f64 else "f32"}
    ms, comp = {}, {}
    for model in ("cbpd", "bond_based", "algorithm1"):
        if model == "algorithm1" and not with_algorithm1:
            ms[model] = None
            continue
        n = steps if model != "algorithm1" else max(3, steps // 40)
        ms[model], comp[model] = time_model(spec, model, n)
    out["ms_per_step"] = ms
    out["compile_s"] = comp
    out["ratio_cbpd_over_bond_based"] = ms["cbpd"] / ms["bond_based"]
    out["speedup_over_algorithm1"] = ms["algorithm1"] / ms["cbpd"] if ms["algorithm1"] else None
    return out


def format_table(r: dict) -> str:
    ms = r["ms_per_step"]
    lines = [f"lattice: {r['n_particles']} particles, {r['n_bonds']} directed bonds, m = {r['m']:g}, "
             f"arch {r['arch']}, {r['precision']}",
             f"{'kernel':<28}{'ms/step':>10}{'vs bond-based':>16}"]
    names = {"cbpd": "conjugated bond, O(N)", "bond_based": "standard bond-based", "algorithm1": "Algorithm 1 (paper)"}
    for k in ("bond_based", "cbpd", "algorithm1"):
        if ms.get(k) is None:
            continue
        lines.append(f"{names[k]:<28}{ms[k]:>10.3f}{ms[k] / ms['bond_based']:>15.2f}x")
    if r.get("speedup_over_algorithm1"):
        lines.append(f"O(N) kernel is {r['speedup_over_algorithm1']:.1f}x faster than Algorithm 1")
    return "\n".join(lines)
