"""The solver's fields on Taichi's SPIR-V back ends (Vulkan): no field overlaps another.

Taichi 1.7's SPIR-V struct compiler lays the fields of an SNode tree out in one buffer,
sorted by byte size and packed without alignment padding, and addresses an element of s
bytes at s * floor(offset / s); a field whose offset is not a multiple of its element size
starts early and overlaps the field before it (tools/repro_vulkan_f64.py is the minimal
case). The solver had such fields: the O(N) forces in f64 on Vulkan were 11 % off, bond-based
ones 150 x (tools/vulkan_vs_cpu.py); it now allocates every scalar field with a multiple of
8 bytes (``cbpd_taichi.layout``). Here:

* on the CPU, against that statement of the layout: every field of a solver, in f64 and f32
  and for each kernel model, is a multiple of 8 bytes, so every offset is aligned whatever the
  order of fields of equal size (a specimen with an odd number of particles and a number of
  bonds that is not a multiple of 8, where fields of n or n_bonds elements of 1 or 4 bytes
  are not);
* on Vulkan (a subprocess; skipped without a Vulkan device, a failure under CI): writing any
  field of a solver leaves every other field as it was, and the forces agree with the CPU's.
"""

import json
import os
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from helpers import require, scene

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
MODELS = ("cbpd", "stretch", "bond_based", "algorithm1")  # stretch: cbpd at nu = 0.3


def _specimen(name: str):
    from cbpd_taichi.specimen import build_specimen

    # a rotated hex lattice of 41 particles and 946 bonds (odd n, n_bonds not a multiple of 8),
    # a no-fail band and a ramp: every field the solver has
    return build_specimen(
        scene(
            geometry__shapes=[{"type": "rectangle", "x": [0, 0.007], "y": [0, 0.005]}],
            lattice__type="hex",
            lattice__angle=17.0,
            material__nu=0.3 if name == "stretch" else 0.2,
            boundary=[
                {
                    "type": "velocity",
                    "region": {"type": "rectangle", "y": [0.004, None]},
                    "components": ["y"],
                    "value": 1.0,
                    "time": {"type": "ramp", "t1": 1e-6},
                },
                {"type": "no_fail", "region": {"type": "rectangle", "y": [0.0035, None]}},
            ],
        )
    )


def _solver(name: str):
    from cbpd_taichi import solver as solver_mod

    spec = _specimen(name)
    return spec, solver_mod.Solver(spec, 1e-8, model="cbpd" if name == "stretch" else name)


def _fields(s) -> dict:
    import taichi as ti

    # the solver's fields (its reference data and state) and its parts' (model, loads, ADR,
    # observables), each field once
    out, seen = {}, set()
    parts = (("", s), ("", s.ref), ("", s.state), ("m.", s.m), ("loads.", s.loads), ("adr.", s.adr), ("obs.", s.obs))
    for prefix, obj in parts:
        for k, f in vars(obj).items():
            if isinstance(f, (ti.ScalarField, ti.MatrixField)) and id(f) not in seen:
                seen.add(id(f))
                out[prefix + k] = f
    return out


def layout(s) -> list[dict]:
    """Per field of solver s: SNode tree, bytes per element, bytes in all."""
    import taichi as ti

    nbytes = {ti.u8: 1, ti.i32: 4, ti.f32: 4, ti.f64: 8}
    out = []
    for k, f in _fields(s).items():
        comps = f.n * f.m if isinstance(f, ti.MatrixField) else 1
        size = nbytes[f.dtype]
        out.append(
            {"name": k, "tree": f.snode.ptr.get_snode_tree_id(), "elem": size, "bytes": f.shape[0] * comps * size}
        )
    return out


def _layout_worker(precision: str):
    import cbpd_taichi

    cbpd_taichi.init("cpu", precision, log_level="error")
    print(json.dumps({name: layout(_solver(name)[1]) for name in MODELS}))


def _misaligned(fields: list[dict]) -> list[str]:
    """Fields whose offset is not a multiple of their element size in the SPIR-V packing (sorted by
    byte size; a stable sort here), and fields whose byte size is not a multiple of 8 (which would
    misalign whatever follows them in another order of equal sizes)."""
    bad = []
    for tree in {f["tree"] for f in fields}:
        offset = 0
        for f in sorted((f for f in fields if f["tree"] == tree), key=lambda f: f["bytes"]):
            if offset % f["elem"]:
                bad.append(f"{f['name']} at offset {offset} ({f['elem']}-byte elements)")
            if f["bytes"] % 8:
                bad.append(f"{f['name']} of {f['bytes']} bytes")
            offset += f["bytes"]
    return bad


@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_every_solver_field_is_a_multiple_of_8_bytes(precision):
    spec = _specimen("cbpd")
    assert spec.n % 2 == 1 and spec.family.n_bonds % 8 != 0  # the case that misaligns
    if precision == "f64":  # the session's runtime
        layouts = {name: layout(_solver(name)[1]) for name in MODELS}
    else:
        code = f"import sys; sys.path.insert(0, {str(HERE)!r}); import test_field_layout as t; t._layout_worker('f32')"
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=ROOT)
        assert proc.returncode == 0, proc.stderr[-3000:]
        layouts = json.loads(proc.stdout.strip().splitlines()[-1])
    for name, fields in layouts.items():
        assert len(fields) > 25 and len({f["tree"] for f in fields}) == 1, name  # one tree per solver
        assert not _misaligned(fields), f"{name} {precision}: {_misaligned(fields)}"


@cache
def _vulkan_works() -> bool:
    code = "import taichi as ti; ti.init(arch=ti.vulkan, log_level='error'); print(ti.lang.impl.current_cfg().arch)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    return r.returncode == 0 and "vulkan" in r.stdout


def _vulkan_worker(precision: str, out: str):
    """On Vulkan: per model, the fields that writing another field changed, and the forces."""
    import taichi as ti

    import cbpd_taichi

    cbpd_taichi.init("vulkan", precision, log_level="error", offline_cache=False)
    assert "vulkan" in str(ti.lang.impl.current_cfg().arch)
    res, overlaps = {}, {}
    for name in MODELS:
        if name == "algorithm1" and precision == "f64":  # SPIR-V has no f64 acos: refused
            try:
                _solver(name)
            except ValueError as exc:
                assert "acos" in str(exc)
            else:
                raise AssertionError("Algorithm 1 in f64 on Vulkan was not refused")
            continue
        spec, s = _solver(name)
        fields = _fields(s)
        found = []
        for k, f in fields.items():
            before = {q: g.to_numpy().copy() for q, g in fields.items()}
            f.fill(7)
            found += [
                f"{k} -> {q}" for q, g in fields.items() if q != k and not np.array_equal(before[q], g.to_numpy())
            ]
        overlaps[name] = found
        spec, s = _solver(name)  # a fresh one: the fills above overwrote the reference data
        s.set_displacement(_displacement(spec))
        res[name] = s.compute_forces()
    np.savez(out, **res)
    print(json.dumps(overlaps))


def _displacement(spec):
    x = spec.x - spec.x.mean(axis=0)
    c, sn = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    return x @ np.array([[c, -sn], [sn, c]]).T - x + 1e-6 * np.random.default_rng(0).standard_normal(x.shape)


@pytest.fixture(scope="module")
def on_vulkan(tmp_path_factory):
    require(_vulkan_works(), "a Vulkan device", "apt-get install mesa-vulkan-drivers libvulkan1")
    out = {}
    for precision in ("f64", "f32"):
        path = tmp_path_factory.mktemp("vk") / f"{precision}.npz"
        code = (
            f"import sys; sys.path.insert(0, {str(HERE)!r}); import test_field_layout as t; "
            f"t._vulkan_worker({precision!r}, {str(path)!r})"
        )
        env = {k: v for k, v in os.environ.items() if k != "CBPD_TI_DEBUG"}
        proc = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=600, cwd=ROOT, env=env
        )
        assert proc.returncode == 0, proc.stderr[-3000:]
        with np.load(path) as z:
            out[precision] = (json.loads(proc.stdout.strip().splitlines()[-1]), {k: z[k] for k in z.files})
    return out


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_no_field_overlaps_another_on_vulkan(on_vulkan, precision):
    overlaps, _ = on_vulkan[precision]
    assert overlaps and all(not v for v in overlaps.values()), overlaps


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_vulkan_forces_match_the_cpu(on_vulkan, precision):
    """Forces on Vulkan against the session's CPU f64 forces: to 1e-12 in f64, to f32's
    rounding (times the conditioning of a 30 degree rotation, as in test_precision.py) in f32;
    Algorithm 1 in f32 to 1e-2 (its arccos of numbers near 1 loses half of f32's digits: the
    CPU's f32 forces are 1.3e-3 off its f64 ones on a 7 mm patch; measured here on Vulkan
    3.6e-3)."""
    _, forces = on_vulkan[precision]
    names = [n for n in MODELS if n in forces]
    assert names == (list(MODELS) if precision == "f32" else list(MODELS[:3]))
    for name in names:
        spec, s = _solver(name)
        s.set_displacement(_displacement(spec))
        cpu = s.compute_forces()
        rel = np.abs(forces[name] - cpu).max() / np.abs(cpu).max()
        tol = 1e-12 if precision == "f64" else 1e-2 if name == "algorithm1" else 1e-3
        assert rel <= tol, f"{name} {precision}: max |F_vulkan - F_cpu| / max |F_cpu| = {rel:.3g}"
