"""The benchmark's lattices (timings themselves are never asserted)."""

import numpy as np

from cbpd_taichi import bench
from cbpd_taichi.model import build_specimen


def test_square_specimen_is_the_scene_specimen():
    """The stencil-built lattice of ``bench --all`` has the particles, families,
    weights and reverse bonds of the scene pipeline (KD-tree, partial areas)."""
    nx, ny, m = 23, 17, 3.0
    a = bench.square_specimen(nx, ny, m)
    b = build_specimen(bench.beam_scene(nx, ny, m))
    assert np.array_equal(a.x, b.x)
    fa, fb = a.family, b.family
    assert np.array_equal(fa.row_ptr, fb.row_ptr) and np.array_equal(fa.col, fb.col)
    assert np.allclose(fa.beta, fb.beta, rtol=0, atol=1e-12)
    assert np.array_equal(fa.rev, fb.rev)
    assert np.allclose(a.vol, b.vol)


def test_reference_lattice_has_the_issue_bond_count():
    """The lattice of the numba / OpenCL yardstick: 228 x 76, delta = 3 dx, |xi| <= delta."""
    spec = build_specimen(bench.beam_scene(family="le"))
    assert spec.family.n_bonds == bench.REFERENCE_BONDS


# --------------------------------------------------------------------------- roofline


def _solver(model, nx=9, ny=7, m=3.0):
    from cbpd_taichi.solver import Solver

    spec = bench.square_specimen(nx, ny, m)
    return Solver(spec, 0.5 * spec.material.stable_dt(), model=model)


def test_field_bytes_include_the_parts_once():
    """The fields of the solver's parts count, by "part.name", and a field two of them hold
    (the loads' ``X`` is the solver's) once: each entry is the bytes of its NumPy copy."""
    s = _solver("cbpd")
    fb = bench.field_bytes(s)
    for name in ("u", "m.fs", "loads.vgroup", "loads.bamp", "adr.lam", "adr.nd"):
        assert name in fb, name
    assert "X" in fb and "loads.X" not in fb
    fields = bench.solver_fields(s)
    assert len({id(f) for f in fields.values()}) == len(fields)
    for name, f in fields.items():
        assert fb[name] == f.to_numpy().nbytes, name
    n, nb = s.n, s.n_bonds
    # what the parts add: fs (n, 2) f64; loads: vgroup, bgroup i32, vmask, vamp, bamp (n, 2), brad f64,
    # gtype i32 and gpar (1, 4) f64 for the one (empty) group; ADR: lam f64, fcur, fold, nd (n, 2) f64
    parts = 16 * n + (4 + 4 + 3 * 16 + 8) * n + 4 + 32 + (8 + 3 * 16) * n
    own = sum(v for k, v in fb.items() if "." not in k)
    assert sum(fb.values()) == own + parts
    assert own > 37 * nb  # col, wgt, xi, ilen, rev, state per directed bond


def test_kernel_bytes_equal_a_count_by_hand():
    """Bytes per step of each kernel, counted here from the kernels' code for a tiny f64
    lattice: per directed bond state u8, col i32, xi 2 f64, ilen f64, wgt f32; per particle
    the fields each kernel reads and writes (a read-modify-write twice, a neighbour gather
    not again, row_ptr n + 1 entries)."""
    assert bench.precision_name() == "f64"
    r = 8
    for model in ("cbpd", "bond_based", "algorithm1"):
        s = _solver(model)
        n, nb = s.n, s.n_bonds
        rp = 4 * (n + 1)
        vec, vec4 = 2 * r, 4 * r
        # the solver's part of the force kernel: u, diss rw, vol, bgroup, v rw, work rw,
        # bext rw, acc, vgroup
        fk = vec + 2 * 8 + r + 4 + 2 * vec + 2 * 8 + 2 * vec + vec + 4
        bond_all = 1 + 4 + 2 * r + r + 4
        got = {k: v["bytes"] for k, v in bench.kernel_bytes(s).items()}
        if model == "cbpd":
            assert not s.stretch_pair
            want = {
                # bonds; row_ptr; u, Sp read, A, fs written
                "m._sums": nb * bond_all + rp + n * (vec + vec4 + vec4 + vec),
                # bonds without ilen; + A, fs read, Sp written, u2 (the drift) written
                "_forces_kick": nb * (1 + 4 + 2 * r + 4) + rp + n * (fk + vec4 + vec + vec4 + vec),
            }
        elif model == "bond_based":
            # + u2 and vh2 (the drift's displacement and half-step velocity) written
            want = {"_forces_kick": nb * bond_all + rp + n * (fk + vec + vec)}
        else:
            want = {
                "_kick_drift": n * (2 * vec + vec + 4 + 2 * vec),  # v rw, acc, vgroup, u rw
                "m._pairs": nb * (1 + 4 + 4 + r + r) + rp + n * (vec + vec),  # g, q written; X, u
                "_forces_kick": nb * (bond_all + 4 + r + r) + rp + n * fk,  # + rev, g, q read
            }
        assert got == want, model
        assert list(got) == list(bench.kernel_traffic(s))


def test_kernel_times_wrap_the_step_and_unwrap():
    """``_kernel_times`` times each kernel of the table once per step and leaves the solver
    as it was: the same displacement as plain steps, no instance attributes left."""
    a, b = _solver("cbpd"), _solver("cbpd")
    rng = np.random.default_rng(1)
    u0 = 1e-8 * rng.standard_normal((a.n, 2))
    a.set_displacement(u0)
    b.set_displacement(u0)
    t = bench._kernel_times(a, 3)
    b.step(3)
    assert set(t) == {"m._sums", "_forces_kick"} and all(v > 0 for v in t.values())
    assert "_forces_kick" not in vars(a) and "_sums" not in vars(a.m)
    assert a.n_steps == 3 and np.array_equal(a.displacements(), b.displacements())


def test_bench_json_carries_the_roofline():
    """A small ``bench``: the roofline keys, a positive triad, the whole step's bytes the sum
    of its kernels', GB/s = bytes / time, and the table printed."""
    import json

    r = bench.run(nx=16, ny=10, steps=2, with_algorithm1=False, reference=False, triad_mib=4)
    r = json.loads(json.dumps(r))
    assert r["triad_gbytes_per_s"] > 0 and r["triad"]["correct"]
    for model in ("cbpd", "bond_based"):
        ks = r["kernels"][model]
        assert r["bytes_per_step"][model] == sum(k["bytes_per_step"] for k in ks) > 0
        g = r["bytes_per_step"][model] / (r["ms_per_step"][model] * 1e-3) / 1e9
        assert np.isclose(r["gbytes_per_s"][model], g)
        assert np.isclose(r["fraction_of_triad"][model], g / r["triad_gbytes_per_s"])
        for k in ks:
            assert np.isclose(k["gbytes_per_s"], k["bytes_per_step"] / (k["ms"] * 1e-3) / 1e9)
    assert [k["kernel"] for k in r["kernels"]["cbpd"]] == ["m._sums", "_forces_kick"]
    assert r["kernels"]["algorithm1"] is None and r["bytes_per_step"]["algorithm1"] is None
    text = bench.format_table(r)
    assert "roofline" in text and "m._sums" in text and "of triad" in text


def test_triad_is_positive_and_correct():
    t = bench.measure_triad(mib=2, repeats=2)
    assert t["gbytes_per_s"] > 0 and t["correct"] and t["mib"] == 2
