"""Benchmarks of one full time step (forces, failure check, update): ``python -m cbpd_taichi
bench``.

* :func:`run`: the notched-beam lattice (228 x 76 particles, dx = 1 mm, m = 3) for
  the O(N) conjugated-bond kernel, the paper's Algorithm-1 kernel and standard
  bond-based PD, in one run (``bench``); with the reference lattice of the issue's numba and
  OpenCL figures.
* :func:`run_all`: square lattices of about 10k, 100k and 1M particles for m = 3
  and m = 6, in f64 and f32 (``bench --all``). Each (case, precision) starts a fresh
  Taichi runtime (``ti.reset()`` then :func:`cbpd_taichi.init` with
  ``offline_cache=False``) for the O(N) and bond-based kernels, timed in it with their
  repeats interleaved where both solvers fit in memory at once (else each in a runtime of
  its own), and another for Algorithm 1; so the compile time is a cold-cache JIT figure
  and the fields of one case are freed before the next. Reported per case: ms/step,
  particle-steps/s, bond updates/s (directed bonds x steps / s), bytes of all the
  solver's Taichi fields per particle (from field shapes and dtypes) and the time of
  Solver construction + first two steps (``compile_s``, cold kernel cache).
* :func:`contact_cost`: the contact term beside the CBPD step (``bench --contact``).

The step counts are small for the big cases (each timed repeat lasts about
``target_s``; best of ``repeats``: this VM has bursts of other load, and the
minimum of short repeats is the figure that repeats), the plain bench interleaves
the kernels' repeats, and the Algorithm-1 reference, O(family^2) per particle, is
only run where it takes a few seconds (see :func:`algorithm1_skip`).

The roofline (bytes each kernel streams, the triad, each kernel's measured memory floor)
is performance engineering of a clone, not of the wheel: ``benchmarks/roofline.py``, which
runs these same timings with a :class:`Probe` of its own.
"""

from __future__ import annotations

import contextlib
import gc
import math
import os
import sys
import time

import numpy as np

from . import models
from .constants import BENCH_MEMORY_SHARE, FAMILY_RULES, PRECISIONS

# the bench is the comparison of three kernels of the registry (cbpd_taichi.models), named
# here once (its results' keys, e.g. ratio_cbpd_over_bond_based, are made of these names):
# the O(N) model, the bond-based baseline and the Algorithm-1 reference. Each model's label,
# memory and bench entry (when to skip it, how many steps to time) are its own.
SUBJECT, BASELINE, REFERENCE = "cbpd", "bond_based", "algorithm1"
MODELS = (SUBJECT, REFERENCE, BASELINE)
ALL_SIZES = {"10k": 10_000, "100k": 100_000, "1M": 1_000_000}
ALL_M = (3.0, 6.0)
ALL_PRECISIONS = PRECISIONS


def label(model: str) -> str:
    """A kernel's name in the tables (its ``label``)."""
    return models.get(model).label


# The issue's yardstick on this 2-core machine: a numba code (bond-based PD, full step)
# takes 1.36 ms and an OpenCL code on the CPU 4.9 ms on the 228 x 76, delta = 3 dx
# lattice with 474,276 directed bonds: the "le" family (|xi| <= delta, no partial cells).
REFERENCE_MS = {"numba bond-based": 1.36, "OpenCL bond-based (CPU)": 4.9}
REFERENCE_BONDS = 474_276


def beam_scene(nx: int = 228, ny: int = 76, m: float = 3.0, dx: float = 1e-3, family: str = FAMILY_RULES[0]) -> dict:
    return {
        "name": "bench",
        "geometry": {"shapes": [{"type": "rectangle", "x": [0, nx * dx], "y": [0, ny * dx]}]},
        "lattice": {"type": "square", "dx": dx},
        "horizon": {"m": m, "family": family},
        "material": {"E": 31.37e9, "nu": 0.2, "rho": 2400.0, "K_Ic": 0.8e6, "plane": "strain", "thickness": dx},
    }


# --------------------------------------------------------------------------- runtime


def arch_name() -> str:
    import taichi as ti

    return str(ti.lang.impl.current_cfg().arch).split(".")[-1]


def precision_name() -> str:
    import taichi as ti

    return "f64" if ti.lang.impl.get_runtime().default_fp == ti.f64 else "f32"


@contextlib.contextmanager
def quiet_stdout():
    """Taichi prints its banner and 'Starting on arch' to stdout: send them to stderr
    so that ``--json`` output stays one JSON object per line."""
    with contextlib.redirect_stdout(sys.stderr):
        yield


def fresh_runtime(arch: str, precision: str, cold_cache: bool = True):
    """A new Taichi runtime (fields of earlier solvers freed), with a cold kernel cache (or,
    ``cold_cache=False``, Taichi's offline cache, as :func:`cbpd_taichi.init` has it)."""
    from . import init

    with quiet_stdout():
        import taichi as ti

        ti.reset()
        init(arch, precision, offline_cache=not cold_cache, log_level="error")


# --------------------------------------------------------------------------- memory


def solver_fields(solver) -> dict:
    """Every Taichi field the solver holds, by name: its own, those of its ``ref`` and
    ``state`` by their names there (``"X"``, ``"u"``, ``"bond"``), then those of its parts one
    level down (``"m.fs"``, ``"loads.vgroup"``, ``"adr.lam"``), each field once (``loads.X``
    is the reference's ``X``)."""
    from taichi.lang.field import Field

    out, seen = {}, set()

    def add(prefix, obj):
        for name, f in vars(obj).items():
            if isinstance(f, Field) and id(f) not in seen:
                seen.add(id(f))
                out[prefix + name] = f

    own = (solver, solver.ref, solver.state)
    for obj in own:
        add("", obj)
    for name, part in vars(solver).items():
        if not isinstance(part, Field) and hasattr(part, "__dict__") and all(part is not o for o in own):
            add(name + ".", part)
    return out


def element_bytes(f) -> int:
    """Bytes of one element of a field (components x dtype size)."""
    from taichi.lang.util import to_numpy_type

    return getattr(f, "n", 1) * getattr(f, "m", 1) * np.dtype(to_numpy_type(f.dtype)).itemsize


def field_bytes(solver) -> dict:
    """Bytes of every Taichi field the solver and its parts hold, by name (see
    :func:`solver_fields`; shape x components x dtype size; Taichi may add a little
    padding)."""
    return {name: int(np.prod(f.shape)) * element_bytes(f) for name, f in solver_fields(solver).items()}


def estimate_field_bytes(n: int, n_bonds: int, precision: str, model: str = SUBJECT) -> int:
    """Approximate field bytes of a Solver before it is built (for the memory check;
    the reported figure is :func:`field_bytes` of the built solver): ~23 reals, 4 f64,
    2 i32 and 1 u8 per particle; per bond col, wgt (f32), rev (i32), state (u8) and
    blen, phi reals; and the model's own fields (``BondModel.field_reals``: the O(N) model's
    sums, Algorithm 1's g, q)."""
    r = 8 if precision == "f64" else 4
    mp, mb = models.get(model).field_reals(n, n_bonds)
    per_particle = (23 + mp) * r + 4 * 8 + 2 * 4 + 1
    per_bond = 4 + 4 + 4 + 1 + (2 + mb) * r
    return n * per_particle + 4 * (n + 1) + n_bonds * per_bond


def mem_available() -> int | None:
    """MemAvailable of /proc/meminfo [B] (None where unknown): :func:`cbpd_taichi.sizing.mem_available`."""
    from .sizing import mem_available as available

    return available()


def peak_rss() -> int | None:
    try:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    except (ImportError, OSError):
        return None


# --------------------------------------------------------------------------- lattices


def square_specimen(nx: int, ny: int, m: float, dx: float = 1e-3):
    """Specimen of a free nx x ny square lattice (the material of :func:`beam_scene`).

    The same particles, families (partial-area weights) and reverse bonds as
    :func:`cbpd_taichi.specimen.build_specimen` of the rectangle (a test checks it),
    built from the lattice stencil: seconds instead of minutes at 1M particles and m = 6.
    """
    from . import lattice as lat
    from .specimen import Specimen, build_specimen

    material = build_specimen(beam_scene(max(8, 2 * math.ceil(m) + 4), max(8, 2 * math.ceil(m) + 4), m, dx)).material
    delta = m * dx
    rule = "partial_area"
    # stencil offsets in (dy, dx) order, so that the columns of each row come out sorted
    R = lat.search_radius(delta, dx, rule)
    k = int(math.ceil(R / dx))
    oy, ox = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
    ox, oy = ox.ravel(), oy.ravel()
    sel = (ox * ox + oy * oy) * dx * dx <= R * R
    sel &= ~((ox == 0) & (oy == 0))
    ox, oy = ox[sel], oy[sel]
    beta_k = lat.family_weights(np.stack([ox, oy], 1) * dx, delta, dx, rule, "square")
    keep = beta_k > 0
    ox, oy, beta_k = ox[keep], oy[keep], beta_k[keep]
    K = len(ox)
    lin = oy * nx + ox
    kinv = np.array([np.flatnonzero((ox == -a) & (oy == -b))[0] for a, b in zip(ox, oy, strict=True)])

    n = nx * ny
    iy, ix = np.divmod(np.arange(n, dtype=np.int64), nx)
    # the same arithmetic as lattice.fill (origin + i a0 + j a1), so x is bitwise the same
    x = np.stack([(0.5 * dx + ix * dx) + iy * 0.0, (0.5 * dx + ix * 0.0) + iy * dx], axis=1)
    tx = (np.arange(nx)[:, None] + ox >= 0) & (np.arange(nx)[:, None] + ox < nx)  # (nx, K)
    ty = (np.arange(ny)[:, None] + oy >= 0) & (np.arange(ny)[:, None] + oy < ny)  # (ny, K)
    valid = tx[ix] & ty[iy]  # (n, K): neighbour c of particle p exists
    del tx, ty
    row_ptr = np.zeros(n + 1, np.int64)
    np.cumsum(valid.sum(axis=1), out=row_ptr[1:])
    nb = int(row_ptr[-1])
    if nb > np.iinfo(np.int32).max or n * K > np.iinfo(np.int32).max:
        raise ValueError("more than 2^31 bonds: the lattice is too large for int32 indices")
    comp = np.cumsum(valid.ravel(), dtype=np.int32)
    comp -= 1  # CSR position of bond (p, c), at p K + c
    col = np.empty(nb, np.int32)
    beta = np.empty(nb, np.float64)
    rev = np.empty(nb, np.int32)
    chunk = max(1, (1 << 22) // K)
    for a in range(0, n, chunk):
        b = min(n, a + chunk)
        pp, cc = np.nonzero(valid[a:b])  # row-major: the CSR order
        pp += a
        q = pp + lin[cc]
        lo, hi = row_ptr[a], row_ptr[b]
        col[lo:hi] = q
        beta[lo:hi] = beta_k[cc]
        rev[lo:hi] = comp[q * K + kinv[cc]]
    del comp, valid
    family = lat.Family(row_ptr.astype(np.int32), col, beta, rev)
    vol = np.full(n, lat.cell_area("square", dx) * material.thickness)
    return Specimen(
        x=x,
        vol=vol,
        family=family,
        material=material,
        dx=dx,
        lattice="square",
        angle=0.0,
        cut=np.zeros(nb, bool),
        nofail=np.zeros(n, bool),
        vgroup=np.full(n, -1, np.int32),
        vmask=np.zeros((n, 2)),
        vamp=np.zeros((n, 2)),
        bgroup=np.full(n, -1, np.int32),
        bamp=np.zeros((n, 2)),
        brad=np.zeros(n),
        cracks=[],
    )


# --------------------------------------------------------------------------- timing


class Probe:
    """A measurement beside the step times, the one way to extend a bench run (the
    roofline of ``benchmarks/roofline.py``: the triad, each kernel alone and its memory
    floor). :func:`time_model`, :func:`time_interleaved`, :func:`run` and :func:`run_case`
    take one as ``probe`` (None: the step times alone) and call, in this order:

    * ``begin()``: at the start of a case, before its solvers (:func:`run_case`: in a fresh
      runtime of the case's precision);
    * ``measure(solvers, steps, ms, repeats)``: after the step timings, the solvers still
      alive: ``solvers``, ``steps`` and ``ms`` are dicts by model of the solver, the steps of
      a timed repeat and the best ms per step, ``repeats`` the step timings' repeats; returns
      {model: dict}, each dict merged into that model's result;
    * ``end(out, res)``: once the case's timings are done (:func:`run_case`: in a fresh
      runtime, the solvers freed; :func:`run`: also for the reference lattice, its
      ``reference_lattice`` dict as ``out``): adds keys to the result ``out`` from the models'
      results ``res`` ({model: result, or None where not timed; all None for a skipped case}).

    This base class measures nothing."""

    def begin(self) -> None:
        pass

    def measure(self, solvers: dict, steps: dict, ms: dict, repeats: int) -> dict:
        return {}

    def end(self, out: dict, res: dict) -> None:
        pass


def prepare(spec, model: str):
    """A Solver of ``model`` on ``spec`` with a small random displacement, its first
    two steps done (JIT of every step kernel): (solver, construct_s, first_step_s)."""
    import taichi as ti

    from .solver import Solver

    t0 = time.perf_counter()
    s = Solver(spec, 0.5 * spec.material.stable_dt(), model=model)
    ti.sync()
    construct_s = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    # a random field small enough that no bond breaks in the timed steps (checked)
    s.set_displacement(2e-8 * spec.dx / 1e-3 * rng.standard_normal((spec.n, 2)))
    t1 = time.perf_counter()
    s.step(2)  # both displacement buffers' kernel variants, and the copy back
    ti.sync()
    return s, construct_s, time.perf_counter() - t1


def timed(s, n_steps: int) -> float:
    """Seconds per step of ``s.step(n_steps)``, then ``ti.sync()``."""
    import taichi as ti

    t0 = time.perf_counter()
    s.step(n_steps)
    ti.sync()
    return (time.perf_counter() - t0) / n_steps


def _steps_for(s, n_steps: int | None, target_s: float, max_steps: int) -> int:
    """``n_steps``, or (None) as many steps as take about ``target_s``, 1 to ``max_steps``."""
    if n_steps is not None:
        return n_steps
    one = timed(s, 1)
    return int(min(max_steps, max(1, round(target_s / max(one, 1e-6)))))


def _result(s, best: float, construct_s: float, first_step_s: float, n_steps: int, repeats: int) -> dict:
    fb = field_bytes(s)
    e = s.energies()
    # a timing is only of the intact lattice: the perturbation must break no bond
    return {
        "ms_per_step": 1e3 * best,
        "compile_s": construct_s + first_step_s,
        "construct_s": construct_s,
        "first_step_s": first_step_s,
        "steps": n_steps,
        "repeats": repeats,
        "field_bytes": sum(fb.values()),
        "finite": bool(np.isfinite(e["strain"])),
        "broken_bonds": e["broken_bonds"],
    }


def time_interleaved(
    spec,
    models,
    n_steps: int | None,
    repeats: int = 9,
    target_s: float = 0.1,
    max_steps: int = 200,
    probe: Probe | None = None,
) -> dict:
    """Time several models on ``spec`` in the current Taichi runtime, their repeats
    interleaved (A, B, A, B, ...), so that a burst of load on the machine hits all of them:
    {model: result}. ``compile_s``: Solver construction (allocation, upload) + first step,
    which JIT compiles every kernel; ``ms_per_step``: best over ``repeats`` of ``n_steps``
    steps (``None``: for each model as many as take about ``target_s``, 1 to ``max_steps``).
    Short repeats and their minimum: this VM's timings have bursts of other load. Then the
    ``probe``'s measurement (:class:`Probe`) on the same solvers."""
    prep = {m: prepare(spec, m) for m in models}
    steps = {m: _steps_for(prep[m][0], n_steps, target_s, max_steps) for m in models}
    best = {m: float("inf") for m in models}
    for _ in range(repeats):
        for m in models:
            best[m] = min(best[m], timed(prep[m][0], steps[m]))
    out = {m: _result(prep[m][0], best[m], prep[m][1], prep[m][2], steps[m], repeats) for m in models}
    if probe is not None:
        solvers = {m: prep[m][0] for m in models}
        extra = probe.measure(solvers, steps, {m: 1e3 * best[m] for m in models}, repeats)
        for m, d in extra.items():
            out[m].update(d)
    return out


def time_model(
    spec,
    model: str,
    n_steps: int | None = None,
    repeats: int = 7,
    target_s: float = 0.1,
    max_steps: int = 200,
    probe: Probe | None = None,
) -> dict:
    """:func:`time_interleaved` of one model: its result."""
    return time_interleaved(spec, (model,), n_steps, repeats, target_s, max_steps, probe)[model]


def run(nx=228, ny=76, m=3.0, steps=25, with_algorithm1=True, reference=True, probe: Probe | None = None) -> dict:
    """The notched-beam lattice, the three kernels in the current runtime (plain
    ``bench``): ms per step, compile time and field bytes per particle of each, CBPD over
    bond-based PD and Algorithm 1 over CBPD; with ``reference``, also the O(N) and
    bond-based kernels on the lattice of the issue's numba and OpenCL figures
    (``reference_lattice``). ``probe``: see :class:`Probe`."""
    from .specimen import build_specimen

    spec = build_specimen(beam_scene(nx, ny, m))
    out = {
        "n_particles": spec.n,
        "n_bonds": spec.family.n_bonds,
        "m": m,
        "arch": arch_name(),
        "precision": precision_name(),
    }
    if probe is not None:
        probe.begin()
    ms, comp, mem = {}, {}, {}
    res = time_interleaved(spec, (SUBJECT, BASELINE), steps, probe=probe)
    if with_algorithm1:
        res[REFERENCE] = time_model(spec, REFERENCE, 2, repeats=3, probe=probe)
    else:
        ms[REFERENCE] = None
        res[REFERENCE] = None
    for model, r in res.items():
        if r:
            ms[model], comp[model], mem[model] = r["ms_per_step"], r["compile_s"], r["field_bytes"] / spec.n
    out["ms_per_step"] = ms
    out["compile_s"] = comp
    out["bytes_per_particle"] = mem
    out["ratio_cbpd_over_bond_based"] = ms[SUBJECT] / ms[BASELINE]
    out["speedup_over_algorithm1"] = ms[REFERENCE] / ms[SUBJECT] if ms[REFERENCE] else None
    if probe is not None:
        probe.end(out, res)
    if reference:
        ref = build_specimen(beam_scene(nx, ny, m, family="le"))
        rres = time_interleaved(ref, (SUBJECT, BASELINE), steps, probe=probe)
        rms = {k: v["ms_per_step"] for k, v in rres.items()}
        out["reference_lattice"] = {
            "family": "le",
            "n_particles": ref.n,
            "n_bonds": ref.family.n_bonds,
            "ms_per_step": rms,
            "reference_ms": dict(REFERENCE_MS),
            "ratio_cbpd_over_bond_based": rms[SUBJECT] / rms[BASELINE],
            "ratio_over_numba": {k: v / REFERENCE_MS["numba bond-based"] for k, v in rms.items()},
        }
        if probe is not None:
            probe.end(out["reference_lattice"], rres)
    return out


def algorithm1_skip(n: int, m: float) -> str | None:
    """Why the O(family^2) Algorithm-1 reference is not timed on a case (None: it is): its
    bench entry's."""
    return skip(REFERENCE, n, m)


def skip(model: str, n: int, m: float) -> str | None:
    """Why ``model`` is not timed on a lattice of n particles, horizon factor m (None: it is)."""
    return models.get(model).bench["skip"](n, m)


def run_case(
    size: str,
    m: float,
    precisions=ALL_PRECISIONS,
    arch: str = "cpu",
    repeats: int = 5,
    target_s: float = 0.15,
    spec=None,
    mem_limit: int | None = None,
    probe: Probe | None = None,
    cold_cache: bool = True,
):
    """Yield one result dict per precision for a square lattice of ~ALL_SIZES[size] particles.

    The O(N) and bond-based kernels run in one runtime with their repeats interleaved
    (:func:`time_interleaved`, ``interleaved`` True in the result) where both solvers fit in
    ``mem_limit`` (default: the memory available) at once, else each in a fresh runtime;
    Algorithm 1 in a runtime of its own. ``probe``: see :class:`Probe` (its ``begin`` and
    ``end`` each in a fresh runtime before and after the case's kernels). ``cold_cache``:
    each runtime without Taichi's offline cache, so that ``compile_s`` is a cold JIT figure
    (False: with the cache, for a quicker run whose compile times mean little)."""
    side = int(round(math.sqrt(ALL_SIZES[size])))
    t0 = time.perf_counter()
    if spec is None:
        spec = square_specimen(side, side, m)
    build_s = time.perf_counter() - t0
    n, nb = spec.n, spec.family.n_bonds
    for prec in precisions:
        r = {
            "case": f"square {side}x{side}, m={m:g}",
            "n_particles": n,
            "n_bonds": nb,
            "m": m,
            "precision": prec,
            "arch": None,
            "specimen_build_s": build_s,
        }
        est = estimate_field_bytes(n, nb, prec)
        avail = mem_limit if mem_limit is not None else mem_available()
        # numpy copies made while the solver uploads: ~ 60 bytes per directed bond
        need = est + 60 * nb
        if avail is not None and need > BENCH_MEMORY_SHARE * avail:
            r.update(
                skipped=f"needs ~{need / 2**30:.1f} GiB, {avail / 2**30:.1f} GiB available",
                arch=arch,
                bytes_per_particle=est / n,
                bytes_per_particle_estimated=True,
                ms_per_step={k: None for k in MODELS},
                compile_s={k: None for k in MODELS},
            )
            if probe is not None:
                probe.end(r, dict.fromkeys(MODELS))
            yield r
            continue
        if probe is not None:
            fresh_runtime(arch, prec, cold_cache)
            probe.begin()
        ms, comp, mem, steps, notes, jit, res = {}, {}, {}, {}, {}, {}, {}
        # CBPD and bond-based PD in one runtime, their repeats interleaved, where both fit in
        # memory at once; else (and Algorithm 1 always) each in a fresh runtime of its own
        pair = (SUBJECT, BASELINE)
        both = est + estimate_field_bytes(n, nb, prec, BASELINE) + 60 * nb
        together = {}
        if avail is None or both <= BENCH_MEMORY_SHARE * avail:
            fresh_runtime(arch, prec, cold_cache)
            r["arch"] = arch_name()
            together = time_interleaved(spec, pair, None, repeats=repeats, target_s=target_s, probe=probe)
            gc.collect()
        r["interleaved"] = sorted(together) == sorted(pair)
        for model in MODELS:
            why = skip(model, n, m)
            if why:
                ms[model] = comp[model] = mem[model] = steps[model] = jit[model] = res[model] = None
                notes[model] = why
                continue
            if model in together:
                t = together[model]
            else:
                fresh_runtime(arch, prec, cold_cache)
                r["arch"] = arch_name()
                t = time_model(
                    spec,
                    model,
                    None,
                    repeats=repeats,
                    target_s=target_s,
                    max_steps=models.get(model).bench["max_steps"](m),
                    probe=probe,
                )
            res[model] = t
            ms[model], comp[model], steps[model] = t["ms_per_step"], t["compile_s"], t["steps"]
            mem[model] = t["field_bytes"] / n
            # the JIT of the three step kernels: first step less a warm step
            jit[model] = {
                "construct_s": t["construct_s"],
                "first_step_s": t["first_step_s"],
                "step_kernels_jit_s": max(0.0, t["first_step_s"] - 2e-3 * t["ms_per_step"]),
            }
            if not t["finite"]:
                notes[model] = "non-finite energy after the timed steps"
            elif t["broken_bonds"]:
                notes[model] = f"{t['broken_bonds']} bonds broke during the timed steps"
            gc.collect()
        fresh_runtime(arch, prec, cold_cache)  # the last solver's fields freed
        c = ms[SUBJECT]
        r.update(
            ms_per_step=ms,
            compile_s=comp,
            compile_detail=jit,
            steps=steps,
            bytes_per_particle=mem[SUBJECT],
            bytes_per_particle_by_kernel=mem,
            bytes_per_bond=(mem[SUBJECT] * n) / nb if nb else None,
            particle_steps_per_s={k: (n / (v * 1e-3) if v else None) for k, v in ms.items()},
            bond_updates_per_s={k: (nb / (v * 1e-3) if v else None) for k, v in ms.items()},
            ratio_cbpd_over_bond_based=c / ms[BASELINE],
            speedup_over_algorithm1=ms[REFERENCE] / c if ms[REFERENCE] else None,
            peak_rss_bytes=peak_rss(),
            loadavg_1min=os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        )
        if probe is not None:
            probe.end(r, res)
        if notes:
            r["notes"] = notes
        yield r
        gc.collect()


def run_all(
    sizes=tuple(ALL_SIZES),
    ms_=ALL_M,
    precisions=ALL_PRECISIONS,
    arch: str = "cpu",
    repeats: int = 5,
    target_s: float = 0.15,
    probe: Probe | None = None,
):
    """Yield the result of every (size, m, precision) case, smallest first."""
    for size in sizes:
        for m in ms_:
            yield from run_case(size, m, precisions, arch, repeats, target_s, probe=probe)
            gc.collect()


# --------------------------------------------------------------------------- output


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def _pct(v):
    return "-" if v is None else f"{100 * v:.0f}%"


def format_table(r: dict) -> str:
    """The text of plain ``bench`` (a result of :func:`run`): ms per step of each kernel and
    its ratio to bond-based PD, then the reference lattice's (with GB/s and the fraction of
    the triad where a probe gave them)."""
    ms = r["ms_per_step"]
    lines = [
        f"lattice: {r['n_particles']} particles, {r['n_bonds']} directed bonds, m = {r['m']:g}, "
        f"arch {r['arch']}, {r['precision']}",
        f"{'kernel':<28}{'ms/step':>10}{'vs bond-based':>16}",
    ]
    for k in (BASELINE, SUBJECT, REFERENCE):
        if ms.get(k) is None:
            continue
        lines.append(f"{label(k):<28}{ms[k]:>10.3f}{ms[k] / ms[BASELINE]:>15.2f}x")
    if r.get("speedup_over_algorithm1"):
        lines.append(f"O(N) kernel is {r['speedup_over_algorithm1']:.1f}x faster than Algorithm 1")
    ref = r.get("reference_lattice")
    if ref:
        rms = ref["ms_per_step"]
        roof = bool(ref.get("gbytes_per_s"))
        lines.append(
            f"reference lattice ({ref['family']} family): {ref['n_particles']} particles, "
            f"{ref['n_bonds']} directed bonds"
        )
        lines.append(
            f"{'kernel':<28}{'ms/step':>10}{'vs numba 1.36 ms':>18}" + (f"{'GB/s':>7}{'of triad':>9}" if roof else "")
        )
        for k in (BASELINE, SUBJECT):
            line = f"{label(k):<28}{rms[k]:>10.3f}{ref['ratio_over_numba'][k]:>17.2f}x"
            if roof:
                g, f = ref["gbytes_per_s"].get(k), (ref.get("fraction_of_triad") or {}).get(k)
                line += f"{_fmt(g, '7.1f')}{_pct(f):>9}"
            lines.append(line)
        lines.append(f"O(N) / bond-based on this lattice: {ref['ratio_cbpd_over_bond_based']:.2f}x")
    return "\n".join(lines)


def all_cases(args):
    """``bench --all``'s cases from the command line's ``--sizes``, ``--m`` and ``--precision``:
    (sizes, ms, precisions), or None after printing the error where a size is unknown."""
    precs = (args.precision,) if args.precision else ALL_PRECISIONS
    sizes = tuple(v.strip() for v in args.sizes.split(",")) if args.sizes else tuple(ALL_SIZES)
    bad = [v for v in sizes if v not in ALL_SIZES]
    if bad:
        print(f"error: --sizes: unknown {bad}; choose from {list(ALL_SIZES)}", file=sys.stderr)
        return None
    ms = tuple(float(v) for v in args.m.split(",")) if args.m else ALL_M
    return sizes, ms, precs


def all_preamble(arch: str) -> str:
    """The first line of ``bench --all``'s table."""
    return (
        f"machine: {machine()}; arch {arch}; cold kernel cache (offline_cache=False); "
        "best of 5 repeats, ms per full step; compile s = Solver construction + first step (cbpd)"
    )


def table_header() -> str:
    """The column heads of ``bench --all``."""
    return (
        f"{'particles':>10} {'m':>2} {'prec':>4} {'bonds':>11} {'B/part':>7} "
        f"{'cbpd ms':>9} {'bb ms':>9} {'alg1 ms':>9} {'cbpd/bb':>7} {'alg1/cbpd':>9} "
        f"{'cbpd Mbond/s':>12} {'cbpd Mpart/s':>12} {'compile s':>10}"
    )


def table_row(r: dict) -> str:
    """One line of ``bench --all`` (a result of :func:`run_case`)."""
    ms = r["ms_per_step"]
    if r.get("skipped"):
        return f"{r['n_particles']:>10} {r['m']:>2g} {r['precision']:>4} {r['n_bonds']:>11}  skipped: {r['skipped']}"
    bu, ps = r["bond_updates_per_s"][SUBJECT], r["particle_steps_per_s"][SUBJECT]
    return (
        f"{r['n_particles']:>10} {r['m']:>2g} {r['precision']:>4} {r['n_bonds']:>11} "
        f"{r['bytes_per_particle']:>7.0f} {_fmt(ms[SUBJECT], '9.3f')} {_fmt(ms[BASELINE], '9.3f')} "
        f"{_fmt(ms[REFERENCE], '9.2f')} {r['ratio_cbpd_over_bond_based']:>7.2f} "
        f"{_fmt(r['speedup_over_algorithm1'], '9.1f')} {bu / 1e6:>12.1f} {ps / 1e6:>12.2f} "
        f"{r['compile_s'][SUBJECT]:>10.2f}"
    )


def machine() -> str:
    name = None
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    name = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = f", load average {os.getloadavg()[0]:.2f}" if hasattr(os, "getloadavg") else ""
    return f"{name or 'unknown CPU'}, {os.cpu_count()} logical cores{load}"


# --------------------------------------------------------------------------- contact
#: the Kalthoff-Winkler lattice at three spacings [m] (20k, 80k, 320k particles)
CONTACT_DX = (1e-3, 5e-4, 2.5e-4)


def contact_cost(dxs=CONTACT_DX, steps: int = 10, repeats: int = 3) -> list[dict]:
    """The cost of particle contact beside the CBPD step, on the Kalthoff-Winkler scene with
    contact on, at each spacing of ``dxs`` [m]: ms per step without and with contact (the same
    lattice, the same dt, best of ``repeats`` interleaved repeats of ``steps`` steps), the
    contact force kernel alone and a rebuild of the cell list, and their ratio to the step."""
    import taichi as ti

    from . import registry, schema
    from .solver import Solver
    from .specimen import build_specimen

    path = registry.resolve("kalthoff_winkler")
    rows = []
    for dx in dxs:
        sets = [f"lattice.dx={dx}", f"material.thickness={dx}"]
        spec_off = build_specimen(schema.load(path, sets))
        spec_on = build_specimen(schema.load(path, [*sets, "contact={}"]))
        dt = 0.5 * spec_on.material.stable_dt()
        rng = np.random.default_rng(0)
        u0 = 2e-8 * dx / 1e-3 * rng.standard_normal((spec_on.n, 2))
        solvers = {}
        for key, spec in (("off", spec_off), ("on", spec_on)):
            s = Solver(spec, dt)
            s.set_displacement(u0)
            s.step(2)
            solvers[key] = s
        term = solvers["on"].terms[0]
        best = {"off": math.inf, "on": math.inf, "force": math.inf, "rebuild": math.inf}
        for _ in range(repeats):
            for key, s in solvers.items():
                ti.sync()
                t0 = time.perf_counter()
                s.step(steps)
                ti.sync()
                best[key] = min(best[key], (time.perf_counter() - t0) / steps * 1e3)
            s = solvers["on"]
            t0 = time.perf_counter()
            for _ in range(steps):
                term._force(s.u, True, True, s.dt)
            ti.sync()
            best["force"] = min(best["force"], (time.perf_counter() - t0) / steps * 1e3)
            t0 = time.perf_counter()
            term.rebuild(s.u)
            ti.sync()
            best["rebuild"] = min(best["rebuild"], (time.perf_counter() - t0) * 1e3)
        rows.append(
            {
                "dx": dx,
                "n_particles": spec_on.n,
                "ms_step_without_contact": best["off"],
                "ms_step_with_contact": best["on"],
                "ms_contact_force": best["force"],
                "ms_rebuild": best["rebuild"],
                "contact_over_step": (best["on"] - best["off"]) / best["off"],
                "force_over_step": best["force"] / best["off"],
                "us_contact_per_particle": (best["on"] - best["off"]) * 1e3 / spec_on.n,
            }
        )
        del solvers
    return rows


def format_contact(rows: list[dict]) -> str:
    out = [
        "contact on the Kalthoff-Winkler lattice (CBPD, f64): ms per step without / with contact, "
        "the contact force kernel, one cell-list rebuild",
        f"{'dx [mm]':>8} {'particles':>10} {'step':>9} {'+contact':>9} {'ratio':>7} {'force':>8} "
        f"{'rebuild':>8} {'ns/particle':>12}",
    ]
    for r in rows:
        out.append(
            f"{r['dx'] * 1e3:8.3g} {r['n_particles']:10,d} {r['ms_step_without_contact']:9.2f} "
            f"{r['ms_step_with_contact']:9.2f} {r['contact_over_step']:+7.1%} {r['ms_contact_force']:8.2f} "
            f"{r['ms_rebuild']:8.2f} {r['us_contact_per_particle'] * 1e3:12.1f}"
        )
    return "\n".join(out)
