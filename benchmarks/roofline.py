"""The roofline of a step: the bytes each kernel streams, the triad and each kernel's measured
memory floor, beside the step times of ``python -m cbpd_taichi bench`` (performance
engineering of a clone: not in the wheel).

    python benchmarks/roofline.py [--no-algorithm1] [--steps N] [--json]     # the notched beam
    python benchmarks/roofline.py --all [--sizes 10k,100k] [--m 3] [--arch cuda] [--json]

(or ``python -m benchmarks.roofline`` from the repository root). The timings are those of
:mod:`cbpd_taichi.bench` (``run``, ``run_case``), run with a :class:`RooflineProbe`, which
adds, per model and kernel:

* the bytes it streams per step, from :func:`kernel_traffic` (a table read off the kernels'
  code) and the solver's field layout (:func:`kernel_bytes`);
* its time alone (:func:`kernel_times`, through the solver's ``kernel_hook``), its GB/s and
  their fraction of a STREAM-like triad in Taichi (:func:`measure_triad`, before and after
  the timings, the faster kept);
* its memory floor: the time of a kernel that streams the same fields in the same loops with
  no arithmetic (:class:`FloorKernel`), and the kernel's time over it.

``tools/gpu_check.sh`` runs ``--all --arch cuda --json`` and ``tools/gpu_table.py`` reads
its rows. No ``from __future__ import annotations`` here: the kernels' annotations must be
objects for ``ti.kernel``.
"""

import argparse
import contextlib
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: sys.path[0] is benchmarks/, the repository root first
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cbpd_taichi import bench  # noqa: E402

TRIAD_MIB = 64  # MiB per triad array: 3 x 64 MiB leave the caches (64 and 512 MiB measure alike here)

# Bytes a step streams, per kernel, read off the kernel code (the common path: no bond
# breaks, every rotation within the series of ``angle_small``), as (field, access) with
# access "r" read, "w" written, "rw" read and written (counted twice). "bond" fields are
# streamed once per directed bond, "particle" fields once per particle. Conventions:
#  * a neighbour gather (src[j], A[j], Sp[j]; X[k], u[k] in the pair loop) is not counted
#    again: on a lattice the neighbours' values hit the cache, so each particle field is
#    fetched from memory once per kernel, as the particle's own entry;
#  * a bond's data re-read within its particle's loop (Algorithm 1's inner pair loop) is in
#    L1 and counted once, as are the reverse bonds' g_alg, q_alg (the neighbours' rows);
#  * a written field counts once, a read-modify-write twice (no write-allocate traffic:
#    the triad is counted the same way, 3 arrays per element, as STREAM does);
#  * ``src``/``dst`` (the two displacement buffers ``u``, ``u2``) and ``vh``/``vh2``
#    alternate between steps; they are named ``u``, ``u2``, ``vh2`` here (same sizes).
# ``_kick_drift`` and ``_copy`` of a fused step run once per ``step(n)`` call, not per step.
_BOND = (("bond", "r"), ("col", "r"), ("xi", "r"), ("ilen", "r"), ("wgt", "r"))
_FK_PARTICLE = (  # the solver's part of _forces_kick: loads, work, kick
    ("row_ptr", "r"),
    ("u", "r"),  # src
    ("diss", "rw"),
    ("vol", "r"),
    ("loads.bgroup", "r"),
    ("v", "rw"),
    ("work", "rw"),
    ("bext", "rw"),
    ("acc", "w"),
    ("loads.vgroup", "r"),
)


def kernel_traffic(solver) -> dict:
    """The fields each kernel of a steady-state step of ``solver`` streams:
    {kernel: {"bond": ((field, access), ...), "particle": (...)}}, the kernels in the
    order a step runs them, named by their attribute path (``"m._sums"`` is the model's
    ``_sums``). See the conventions above (neighbour gathers counted once)."""
    model = solver.model
    drift = (("u2", "w"),)  # the fused first half of the next step: dst = src + dt v
    if model == "cbpd":
        pair_bond = (("bond", "r"), ("col", "r"), ("xi", "r"), ("wgt", "r"))
        if solver.m.stretch_pair:
            pair_bond += (("ilen", "r"),)
        return {
            # failure test, sums S0, S1, S2 into A and the stretch force fs
            "m._sums": {
                "bond": _BOND,
                "particle": (("row_ptr", "r"), ("u", "r"), ("m.Sp", "r"), ("m.A", "w"), ("m.fs", "w")),
            },
            # the bond-pair force from A, Sp = A (after_force, then kd_extra), kick, drift
            "_forces_kick": {
                "bond": pair_bond,
                "particle": _FK_PARTICLE + (("m.A", "r"), ("m.fs", "r"), ("m.Sp", "w")) + drift,
            },
        }
    if model == "bond_based":
        return {"_forces_kick": {"bond": _BOND, "particle": _FK_PARTICLE + drift + (("vh2", "w"),)}}
    if model == "algorithm1":
        return {
            "_kick_drift": {
                "bond": (),
                "particle": (("v", "rw"), ("acc", "r"), ("loads.vgroup", "r"), ("u", "rw")),
            },
            "m._pairs": {
                "bond": (("bond", "r"), ("col", "r"), ("wgt", "r"), ("m.g_alg", "w"), ("m.q_alg", "w")),
                "particle": (("row_ptr", "r"), ("X", "r"), ("u", "r")),
            },
            "_forces_kick": {
                "bond": _BOND + (("rev", "r"), ("m.g_alg", "r"), ("m.q_alg", "r")),
                "particle": _FK_PARTICLE,
            },
        }
    raise ValueError(f"no traffic table for model {model!r}")


def kernel_bytes(solver) -> dict:
    """Bytes each kernel of :func:`kernel_traffic` moves per step, from the solver's field
    layout (entries x components x dtype size of each field): {kernel: {"bytes", "bond",
    "particle"}} (``bond`` + ``particle`` = ``bytes``)."""
    from cbpd_taichi import layout

    fields = bench.solver_fields(solver)
    out = {}
    for kernel, kinds in kernel_traffic(solver).items():
        part = {}
        for kind, entries in kinds.items():
            total = 0
            for name, access in entries:
                f = fields[name]
                # the elements a kernel streams: a field's own length, not its alignment padding
                total += layout.length(f) * bench.element_bytes(f) * (2 if access == "rw" else 1)
            part[kind] = total
        out[kernel] = {"bytes": part["bond"] + part["particle"], **part}
    return out


class FloorKernel:
    """The memory floor of a step kernel, measured: a kernel that streams the fields
    ``kernel`` of :func:`kernel_traffic` streams, in the same loops (particles, and the
    bonds of each in CSR order) but with no arithmetic beyond a sum. Each field the step
    kernel reads is summed; each one it writes is read and written back unchanged
    (``x + z * a``, with z = 0 given at run time, so the compiler cannot drop the store); the
    per-particle sum goes to a sink field of its own (one real more per particle than the
    step kernel writes). The neighbour gathers are left out, as the byte count leaves them
    (they hit the cache). What the step kernel takes beyond this floor's time is its
    arithmetic, not its memory traffic.

    ``call(z=0.0)`` runs it (``z`` != 0 changes the written fields: for tests), ``sink``
    holds the sums, ``destroy()`` frees the sink."""

    def __init__(self, solver, kernel: str):
        import taichi as ti

        fields = bench.solver_fields(solver)
        table = kernel_traffic(solver)[kernel]
        real = solver.real

        def shape(f):  # (kind, n, m): 0 a scalar, 1 a vector of n, 2 an n x m matrix field
            if not hasattr(f, "n"):
                return (0, 1, 1)
            return (1 if f.m == 1 else 2, f.n, f.m)

        def split(kind):
            ents = [(fields[name], access) for name, access in table[kind] if name != "row_ptr"]
            reads = tuple((f, *shape(f)) for f, acc in ents if "r" in acc)
            writes = tuple((f, *shape(f)) for f, acc in ents if "w" in acc)
            for f, *_ in writes:
                if f.dtype not in (ti.f32, ti.f64):
                    raise ValueError(f"floor of {kernel}: a written field of dtype {f.dtype} (only reals)")
            return reads, writes

        b_reads, b_writes = split("bond")
        p_reads, p_writes = split("particle")
        fb = ti.FieldsBuilder()
        self.sink = ti.field(real)
        fb.dense(ti.i, solver.n).place(self.sink)
        self._tree = fb.finalize()
        sink, row_ptr, n = self.sink, solver.row_ptr, solver.n

        def total(v, kind, n, m):
            a = ti.cast(0.0, real)
            if ti.static(kind == 0):
                a = ti.cast(v, real)
            elif ti.static(kind == 1):
                for p in ti.static(range(n)):
                    a += ti.cast(v[p], real)
            else:
                for p, q in ti.static(ti.ndrange(n, m)):
                    a += ti.cast(v[p, q], real)
            return a

        total.__annotations__ = {"kind": ti.template(), "n": ti.template(), "m": ti.template()}
        total = ti.func(total)

        def floor(z):
            for i in range(n):
                a = ti.cast(0.0, real)
                for b in range(row_ptr[i], row_ptr[i + 1]):
                    for k in ti.static(range(len(b_reads))):
                        a += total(b_reads[k][0][b], b_reads[k][1], b_reads[k][2], b_reads[k][3])
                    for k in ti.static(range(len(b_writes))):
                        b_writes[k][0][b] = b_writes[k][0][b] + ti.cast(z, real) * a
                for k in ti.static(range(len(p_reads))):
                    a += total(p_reads[k][0][i], p_reads[k][1], p_reads[k][2], p_reads[k][3])
                for k in ti.static(range(len(p_writes))):
                    p_writes[k][0][i] = p_writes[k][0][i] + ti.cast(z, real) * a
                sink[i] = a

        floor.__annotations__ = {"z": ti.f64}
        self._kernel = ti.kernel(floor)
        self.kernel = kernel

    def call(self, z: float = 0.0):
        self._kernel(z)

    def destroy(self):
        self._tree.destroy()


def floor_times(s, n_calls: int, floors: dict) -> dict:
    """Seconds per call of each kernel's :class:`FloorKernel` of ``floors`` (kernel ->
    FloorKernel), ``n_calls`` back to back, then ``ti.sync()``."""
    import taichi as ti

    out = {}
    for name in kernel_traffic(s):
        f = floors[name]
        f.call()  # compiled outside the timing
        ti.sync()
        t0 = time.perf_counter()
        for _ in range(n_calls):
            f.call()
        ti.sync()
        out[name] = (time.perf_counter() - t0) / n_calls
    return out


@contextlib.contextmanager
def floor_kernels(s):
    """The :class:`FloorKernel` of each kernel of ``s`` (kernel -> FloorKernel), freed after."""
    fl = {}
    try:
        for k in kernel_traffic(s):
            fl[k] = FloorKernel(s, k)
        yield fl
    finally:
        for f in fl.values():
            f.destroy()


def kernel_times(s, n_steps: int) -> dict:
    """Seconds per call of each kernel of :func:`kernel_traffic` over ``s.step(n_steps)``,
    each call bracketed by ``ti.sync()``: the solver's own step, timed through its
    ``kernel_hook`` (:meth:`cbpd_taichi.solver.Solver.launch`), which is None again after."""
    import taichi as ti

    names = list(kernel_traffic(s))
    spent = dict.fromkeys(names, 0.0)
    calls = dict.fromkeys(names, 0)

    def hook(name, launch):
        if name not in spent:  # a kernel outside the table (_kick_drift, _copy of a fused step)
            return launch()
        ti.sync()
        t0 = time.perf_counter()
        r = launch()
        ti.sync()
        spent[name] += time.perf_counter() - t0
        calls[name] += 1
        return r

    if s.kernel_hook is not None:
        raise ValueError("the solver has a kernel_hook already")
    s.kernel_hook = hook
    try:
        s.step(n_steps)
    finally:
        s.kernel_hook = None
    return {k: spent[k] / max(calls[k], 1) for k in names}


def measure_triad(mib: int = TRIAD_MIB, repeats: int = 7, min_s: float = 0.02) -> dict:
    """STREAM-like triad a = b + s c in Taichi on the current back end: three f32 fields of
    ``mib`` MiB each (beyond the caches), best of ``repeats`` groups of back-to-back calls
    of at least ``min_s`` seconds, ``ti.sync()`` after each group; 3 x ``mib`` MiB counted
    per call (the written array once, as STREAM counts). The fields are freed after."""
    import taichi as ti

    def triad(a, b, c, s):
        for i in a:
            a[i] = b[i] + s * c[i]

    triad.__annotations__ = {"a": ti.template(), "b": ti.template(), "c": ti.template(), "s": ti.f32}
    triad = ti.kernel(triad)

    n = mib * 2**20 // 4
    fb = ti.FieldsBuilder()
    a, b, c = ti.field(ti.f32), ti.field(ti.f32), ti.field(ti.f32)
    for f in (a, b, c):
        fb.dense(ti.i, n).place(f)
    tree = fb.finalize()
    try:
        b.fill(1.0)
        c.fill(2.0)
        a.fill(0.0)
        triad(a, b, c, 3.0)  # compile, first touch
        ti.sync()
        t0 = time.perf_counter()
        triad(a, b, c, 3.0)
        ti.sync()
        k = max(1, math.ceil(min_s / max(time.perf_counter() - t0, 1e-9)))
        best = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(k):
                triad(a, b, c, 3.0)
            ti.sync()
            best = min(best, (time.perf_counter() - t0) / k)
        ok = bool(np.allclose(a.to_numpy()[:: max(1, n // 1000)], 7.0))
    finally:
        tree.destroy()
    return {"gbytes_per_s": 3 * n * 4 / best / 1e9, "ms": 1e3 * best, "mib": mib, "calls": k, "correct": ok}


def roofline(s, ms_per_step: float, kernel_s: dict, triad_gbs: float | None, floor_s: dict | None = None) -> dict:
    """Bytes per step, achieved GB/s and fraction of the triad, per kernel (from
    ``kernel_s``, seconds per call of :func:`kernel_times`) and for the whole step (from
    ``ms_per_step``, the unsynchronised step); with ``floor_s`` (seconds per call of each
    kernel's :class:`FloorKernel`), the measured memory floor [ms] of each kernel and of
    the step (their sum) and each time over its floor (``over_floor``)."""
    kb = kernel_bytes(s)
    n, nb = s.n, max(s.n_bonds, 1)
    kernels = []
    for name, b in kb.items():
        t = kernel_s[name]
        gbs = b["bytes"] / t / 1e9
        kernels.append(
            {
                "kernel": name,
                "bytes_per_step": b["bytes"],
                "bytes_per_bond": b["bond"] / nb,
                "bytes_per_particle": b["particle"] / n,
                "ms": 1e3 * t,
                "gbytes_per_s": gbs,
                "fraction_of_triad": gbs / triad_gbs if triad_gbs else None,
                "floor_ms": 1e3 * floor_s[name] if floor_s else None,
                "over_floor": t / floor_s[name] if floor_s else None,
            }
        )
    total = sum(b["bytes"] for b in kb.values())
    gbs = total / (ms_per_step * 1e-3) / 1e9
    floor_ms = 1e3 * sum(floor_s.values()) if floor_s else None
    return {
        "bytes_per_step": total,
        "gbytes_per_s": gbs,
        "fraction_of_triad": gbs / triad_gbs if triad_gbs else None,
        "kernels_ms": 1e3 * sum(kernel_s.values()),
        "floor_ms": floor_ms,
        "over_floor": ms_per_step / floor_ms if floor_ms else None,
        "kernels": kernels,
    }


def with_triad(roof: dict, triad_gbs: float | None) -> dict:
    """``roof`` (of :func:`roofline`) with its fractions of ``triad_gbs`` [GB/s]."""
    f = (lambda g: g / triad_gbs) if triad_gbs else (lambda g: None)
    return {
        **roof,
        "fraction_of_triad": f(roof["gbytes_per_s"]),
        "kernels": [{**k, "fraction_of_triad": f(k["gbytes_per_s"])} for k in roof["kernels"]],
    }


def _best_kernel_times(samples) -> dict:
    return {k: min(t[k] for t in samples) for k in samples[0]}


def _roofline_keys(res: dict, triad: dict | None) -> dict:
    """The ``--json`` keys of the roofline for the models' results ``res`` (model -> result
    of ``bench.time_model`` with a :class:`RooflineProbe`, None where not timed)."""
    roof = {k: (v["roofline"] if v else None) for k, v in res.items()}
    return {
        "triad_gbytes_per_s": triad["gbytes_per_s"] if triad else None,
        "triad": triad,
        "bytes_per_step": {k: (r["bytes_per_step"] if r else None) for k, r in roof.items()},
        "gbytes_per_s": {k: (r["gbytes_per_s"] if r else None) for k, r in roof.items()},
        "fraction_of_triad": {k: (r["fraction_of_triad"] if r else None) for k, r in roof.items()},
        "floor_ms_per_step": {k: (r.get("floor_ms") if r else None) for k, r in roof.items()},
        "over_floor": {k: (r.get("over_floor") if r else None) for k, r in roof.items()},
        "kernels": {k: (r["kernels"] if r else None) for k, r in roof.items()},
    }


def floor_ratio(keys: dict) -> float | None:
    """CBPD's memory floor over bond-based PD's (of :func:`_roofline_keys`): the ratio of
    the step times if both ran at the speed of their memory traffic alone."""
    f = keys.get("floor_ms_per_step") or {}
    return f["cbpd"] / f["bond_based"] if f.get("cbpd") and f.get("bond_based") else None


def best_triad(*samples: dict) -> dict:
    """The fastest of several triad measurements, with all their figures."""
    best = max(samples, key=lambda t: t["gbytes_per_s"])
    return {**best, "samples_gbytes_per_s": [t["gbytes_per_s"] for t in samples]}


class RooflineProbe(bench.Probe):
    """The roofline as a :class:`cbpd_taichi.bench.Probe`: the triad at ``begin`` and again
    at the first ``end`` after it (the faster kept, for the case and its reference lattice);
    at ``measure``, each model's kernels timed alone and their floors, interleaved over the
    models as many repeats as the step timings (2 where a repeat lasts over a second); at
    ``end``, the roofline keys (:func:`_roofline_keys`), the floor ratio and the bytes ratio
    of CBPD over bond-based PD."""

    def __init__(self, triad_mib: int = TRIAD_MIB):
        self.triad_mib = triad_mib
        self.triad0 = self.triad = None

    def begin(self):
        self.triad0 = measure_triad(self.triad_mib)
        self.triad = None

    def measure(self, solvers, steps, ms, repeats):
        if any(ms[m] * steps[m] >= 1e3 for m in solvers):
            repeats = min(repeats, 2)
        kt = {m: [] for m in solvers}
        ft = {m: [] for m in solvers}
        with contextlib.ExitStack() as stack:
            fl = {m: stack.enter_context(floor_kernels(s)) for m, s in solvers.items()}
            for _ in range(repeats):
                for m, s in solvers.items():
                    kt[m].append(kernel_times(s, steps[m]))
                    ft[m].append(floor_times(s, steps[m], fl[m]))
        return {
            m: {"roofline": roofline(s, ms[m], _best_kernel_times(kt[m]), None, _best_kernel_times(ft[m]))}
            for m, s in solvers.items()
        }

    def end(self, out, res):
        if all(v is None for v in res.values()):  # a skipped case
            out.update(_roofline_keys(res, None))
            return
        if self.triad is None:
            self.triad = best_triad(self.triad0, measure_triad(self.triad_mib))
        g = self.triad["gbytes_per_s"]
        for r in res.values():
            if r:
                r["roofline"] = with_triad(r["roofline"], g)
        out.update(_roofline_keys(res, self.triad))
        out["floor_ratio_cbpd_over_bond_based"] = floor_ratio(out)
        b = out["bytes_per_step"]
        out["bytes_ratio_cbpd_over_bond_based"] = b["cbpd"] / b["bond_based"] if b.get("bond_based") else None


def run(nx=228, ny=76, m=3.0, steps=25, with_algorithm1=True, reference=True, triad_mib=TRIAD_MIB) -> dict:
    """``bench.run`` with the roofline (:class:`RooflineProbe`, ``triad_mib`` MiB per triad
    array), and the triad on arrays the size of the CBPD step's bytes (``triad_footprint``)."""
    out = bench.run(nx, ny, m, steps, with_algorithm1, reference, probe=RooflineProbe(triad_mib))
    # the same triad on arrays the size of the CBPD step's bytes (3 arrays): the bandwidth of
    # the cache level that holds a lattice this small (the beam's ~40 MB stays in a large L3)
    out["triad_footprint"] = measure_triad(max(1, math.ceil(out["bytes_per_step"]["cbpd"] / 3 / 2**20)))
    return out


def run_case(
    size,
    m,
    precisions=bench.ALL_PRECISIONS,
    arch="cpu",
    repeats=5,
    target_s=0.15,
    spec=None,
    mem_limit=None,
    triad_mib=TRIAD_MIB,
    cold_cache=True,
):
    """``bench.run_case`` with the roofline (:class:`RooflineProbe`)."""
    probe = RooflineProbe(triad_mib)
    yield from bench.run_case(size, m, precisions, arch, repeats, target_s, spec, mem_limit, probe, cold_cache)


def run_all(
    sizes=tuple(bench.ALL_SIZES),
    ms_=bench.ALL_M,
    precisions=bench.ALL_PRECISIONS,
    arch="cpu",
    repeats=5,
    target_s=0.15,
    triad_mib=TRIAD_MIB,
):
    """``bench.run_all`` with the roofline (:class:`RooflineProbe`)."""
    yield from bench.run_all(sizes, ms_, precisions, arch, repeats, target_s, probe=RooflineProbe(triad_mib))


# --------------------------------------------------------------------------- output


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


SHORT = {"cbpd": "CBPD O(N)", "bond_based": "bond-based", "algorithm1": "Algorithm 1"}


def _pct(v):
    return "-" if v is None else f"{100 * v:.0f}%"


def roofline_lines(r: dict, indent: str = "") -> list[str]:
    """The roofline table of a result of :func:`run` or :func:`run_case`: per kernel the
    bytes per step (per directed bond and per particle), ms, GB/s and fraction of the triad;
    per model the whole step (its unsynchronised ms/step)."""
    t = r.get("triad") or {}
    samples = ", ".join(f"{g:.1f}" for g in t.get("samples_gbytes_per_s", []))
    lines = [
        f"{indent}roofline: triad a = b + s c in Taichi, 3 x {t.get('mib', '?')} MiB f32: "
        f"{_fmt(r.get('triad_gbytes_per_s'), '.1f')} GB/s (best of {samples or '-'})",
        f"{indent}bytes per step from the field layout: each field once per kernel (neighbour gathers hit "
        "cache on a lattice: not counted again), writes once (as the triad counts)",
        f"{indent}floor: the same fields streamed in the same loops with no arithmetic (measured); "
        "x floor: the kernel's time over it",
        f"{indent}{'model':<12}{'kernel':<14}{'B/bond':>7}{'B/part':>8}{'MB/step':>9}{'ms':>9}{'GB/s':>7}"
        f"{'of triad':>9}{'floor ms':>9}{'x floor':>8}",
    ]
    for model in ("bond_based", "cbpd", "algorithm1"):
        ks = (r.get("kernels") or {}).get(model)
        if not ks:
            continue
        for k in ks:
            lines.append(
                f"{indent}{SHORT[model]:<12}{k['kernel']:<14}{k['bytes_per_bond']:>7.1f}{k['bytes_per_particle']:>8.1f}"
                f"{k['bytes_per_step'] / 1e6:>9.2f}{k['ms']:>9.3f}{k['gbytes_per_s']:>7.1f}"
                f"{_pct(k['fraction_of_triad']):>9}{_fmt(k.get('floor_ms'), '9.3f')}{_fmt(k.get('over_floor'), '8.2f')}"
            )
        bb = sum(k["bytes_per_bond"] for k in ks)
        bp = sum(k["bytes_per_particle"] for k in ks)
        lines.append(
            f"{indent}{SHORT[model]:<12}{'whole step':<14}{bb:>7.1f}{bp:>8.1f}"
            f"{r['bytes_per_step'][model] / 1e6:>9.2f}{r['ms_per_step'][model]:>9.3f}"
            f"{r['gbytes_per_s'][model]:>7.1f}{_pct(r['fraction_of_triad'][model]):>9}"
            f"{_fmt((r.get('floor_ms_per_step') or {}).get(model), '9.3f')}"
            f"{_fmt((r.get('over_floor') or {}).get(model), '8.2f')}"
        )
    tf = r.get("triad_footprint")
    if tf:
        lines.append(
            f"{indent}the triad on 3 x {tf['mib']} MiB, the CBPD step's bytes: {tf['gbytes_per_s']:.1f} GB/s "
            "(where that is above the triad, the lattice runs from cache)"
        )
    br = r.get("bytes_ratio_cbpd_over_bond_based")
    if br and r.get("ratio_cbpd_over_bond_based"):
        fr = r.get("floor_ratio_cbpd_over_bond_based")
        lines.append(
            f"{indent}CBPD / bond-based: {br:.2f}x the bytes, {_fmt(fr, '.2f')}x the memory floor, "
            f"{r['ratio_cbpd_over_bond_based']:.2f}x the time"
        )
    return lines


def format_table(r: dict) -> str:
    """The text of plain ``bench`` with the roofline table after the notched beam's."""
    text = bench.format_table(r)
    if not r.get("kernels"):
        return text
    lines = text.splitlines()
    at = next((i for i, ln in enumerate(lines) if ln.startswith("reference lattice")), len(lines))
    return "\n".join(lines[:at] + roofline_lines(r) + lines[at:])


def table_header() -> str:
    """``bench --all``'s column heads and the roofline's."""
    return bench.table_header() + (
        f" {'triad GB/s':>10} {'cbpd GB/s':>9} {'%triad':>6} {'bb GB/s':>7} {'%triad':>6} {'B ratio':>7} "
        f"{'floor ratio':>11} {'cbpd x fl':>9} {'bb x fl':>7}"
    )


def table_row(r: dict, kernels: bool = True) -> str:
    """One line of ``bench --all`` with the roofline's columns; with ``kernels``, then the
    case's roofline table."""
    line = bench.table_row(r)
    if r.get("skipped"):
        return line
    g, f = r.get("gbytes_per_s") or {}, r.get("fraction_of_triad") or {}
    of = r.get("over_floor") or {}
    line += (
        f" {_fmt(r.get('triad_gbytes_per_s'), '10.1f')} "
        f"{_fmt(g.get('cbpd'), '9.1f')} {_pct(f.get('cbpd')):>6} {_fmt(g.get('bond_based'), '7.1f')} "
        f"{_pct(f.get('bond_based')):>6} {_fmt(r.get('bytes_ratio_cbpd_over_bond_based'), '7.2f')} "
        f"{_fmt(r.get('floor_ratio_cbpd_over_bond_based'), '11.2f')} {_fmt(of.get('cbpd'), '9.2f')} "
        f"{_fmt(of.get('bond_based'), '7.2f')}"
    )
    if kernels and r.get("kernels"):
        line = "\n".join([line, *roofline_lines(r, indent=" " * 11)])
    return line


def main(argv=None) -> int:
    from cbpd_taichi.constants import ARCHS, PRECISIONS

    p = argparse.ArgumentParser(
        prog="python benchmarks/roofline.py",
        description="bench's step timings with the roofline: bytes per kernel, the triad, the memory floors",
    )
    p.add_argument("--arch", default=ARCHS[0], choices=ARCHS)
    p.add_argument("--precision", default=None, choices=PRECISIONS, help="default f64; with --all: both")
    p.add_argument("--steps", type=int, default=25, help="timed steps per repeat of the notched-beam case")
    p.add_argument("--no-algorithm1", action="store_true", help="skip the slow reference kernel")
    p.add_argument("--all", action="store_true", help="bench --all's square lattices (10k, 100k, 1M; m = 3, 6)")
    p.add_argument("--sizes", default=None, help="with --all: subset of 10k,100k,1M")
    p.add_argument("--m", default=None, help="with --all: subset of the horizons, e.g. 3 or 3,6")
    p.add_argument("--target-s", type=float, default=0.15, help="with --all: seconds per timed repeat")
    p.add_argument("--triad-mib", type=int, default=TRIAD_MIB, help="MiB per triad array")
    p.add_argument("--json", action="store_true", help="JSON (with --all: one object per line per case)")
    args = p.parse_args(argv)
    if args.all:
        cases = bench.all_cases(args)
        if cases is None:
            return 2
        sizes, ms, precs = cases
        if not args.json:
            print(bench.all_preamble(args.arch))
            print(table_header())
        for r in run_all(sizes, ms, precs, args.arch, target_s=args.target_s, triad_mib=args.triad_mib):
            print(json.dumps(r) if args.json else table_row(r), flush=True)
            if not args.json:
                for k, why in (r.get("notes") or {}).items():
                    print(f"{'':>10}   {k}: {why}")
        return 0
    bench.fresh_runtime(args.arch, args.precision or "f64")
    r = run(steps=args.steps, with_algorithm1=not args.no_algorithm1, triad_mib=args.triad_mib)
    print(json.dumps(r) if args.json else format_table(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
