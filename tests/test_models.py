"""The model registry (cbpd_taichi.models): a second model is one class and one ``register``
call. The model here, a bond-based model with a linear ("conical") micromodulus profile,
lives in the tests only; the solver runs it unchanged, its forces are the exact gradient of
its energy and its energy is the closed form of its micromodulus."""

from pathlib import Path

import numpy as np
import pytest
import taichi as ti
from helpers import fd_forces, scene

from cbpd_taichi import models
from cbpd_taichi.models import bonds
from cbpd_taichi.solver import Solver
from cbpd_taichi.specimen import build_specimen

PATCH = [{"type": "rectangle", "x": [0, 0.006], "y": [0, 0.006]}]
DATA = Path(__file__).parent / "data"


@ti.data_oriented
class ConicalBondBased(bonds.BondModel):
    """Bond-based PD with the micromodulus c(xi) = c_n (3/2 - |xi|/delta) [J/m^7]:
    W_i = 1/4 sum_j c(xi_ij) |xi_ij| s_ij^2 w_ij, f_p = sum_j w_pj c(xi_pj) s_pj e_pj.
    No failure (its failure energy is bond-based PD's, which no kernel of it uses); a kernel
    run with a bond-based material (``reference``)."""

    name = "test_conical"
    label = "conical bond-based (test)"
    reference = True

    @ti.func
    def _c(self, il):
        return self.c_n * (1.5 - self.inv_delta / il)

    @ti.func
    def failure_energy(self, s, il, q):
        return 0.5 * self._c(il) * s * s

    @ti.func
    def internal(self, p, fail: ti.template(), src: ti.template(), dt, vh: ti.template()):
        sv = self.s
        f = ti.Vector([0.0, 0.0], self.real)
        up = src[p]
        for b in range(sv.ref.row_ptr[p], sv.ref.row_ptr[p + 1]):
            j, xi, eta, y = bonds.bond(sv, b, src, up)
            il = sv.ref.ilen[b]
            s, sl = bonds.stretch(xi, eta, y, il)
            f += ti.select(sv.state.bond[b] != 0, self._c(il) * bonds.weight(sv, b) * sl, 0.0) * y
        return f, ti.cast(0.0, self.real)

    @ti.func
    def strain_density(self, p):
        sv = self.s
        e = ti.cast(0.0, self.real)
        up = sv.state.u[p]
        for b in range(sv.ref.row_ptr[p], sv.ref.row_ptr[p + 1]):
            j, xi, eta, y = bonds.bond(sv, b, sv.state.u, up)
            il = sv.ref.ilen[b]
            s, _ = bonds.stretch(xi, eta, y, il)
            e += ti.select(sv.state.bond[b] != 0, 0.25 * self._c(il) * s * s * bonds.weight(sv, b) / il, 0.0)
        return e


@pytest.fixture(scope="module")
def conical():
    models.register(ConicalBondBased)
    yield ConicalBondBased
    models.MODELS.pop(ConicalBondBased.name)


def specimen():
    return build_specimen(scene(geometry__shapes=PATCH))


def test_registry_lists_the_shipped_models_and_refuses_unknown_names():
    assert {"cbpd", "bond_based", "algorithm1"} <= set(models.names())
    with pytest.raises(ValueError, match="unknown kernel model 'no_such'.*cbpd"):
        models.get("no_such")
    with pytest.raises(TypeError):
        models.register(object)
    # the scene's and the CLI's choices are the registry's models that are not kernel
    # references, the shipped ones known without importing them (the schema imports no Taichi)
    for name, (mod, cls, choice) in models.SHIPPED.items():
        c = models.get(name)
        assert (c.__module__, c.__name__, c.reference) == (f"cbpd_taichi.models.{mod}", cls, not choice)
    assert models.scene_names() == tuple(n for n in models.names() if not models.get(n).reference)
    from cbpd_taichi import schema
    from cbpd_taichi.cli import build_parser

    assert schema.SCENE.fields["material"].fields["model"].choices() == models.scene_names()
    calibrate = build_parser()._subparsers._group_actions[0].choices["calibrate"]
    (opt,) = [a for a in calibrate._actions if "--model" in a.option_strings]
    assert tuple(opt.choices) == models.scene_names()


def test_register_refuses_an_incomplete_model_naming_what_is_missing():
    @ti.data_oriented
    class NoForces(bonds.BondModel):
        name = "test_incomplete"

    with pytest.raises(TypeError) as e:
        models.register(NoForces)
    msg = str(e.value)
    for what in ("label", "internal", "strain_density", "failure_energy", "calibrate"):
        assert what in msg, msg
    assert "test_incomplete" not in models.names()

    class NoName(ConicalBondBased):
        name = ""

    with pytest.raises(TypeError, match=r"lacks: name \("):
        models.register(NoName)

    class PairWithoutTerms(ConicalBondBased):
        name = "test_pair_without_terms"
        has_pair = True

    with pytest.raises(TypeError, match="bond_terms"):
        models.register(PairWithoutTerms)

    class Shadow(ConicalBondBased):
        name = "cbpd"

    with pytest.raises(TypeError, match="shipped"):
        models.register(Shadow)


def test_a_registered_model_runs_in_the_solver(conical):
    spec = specimen()
    s = Solver(spec, 1e-8, model="test_conical")
    assert s.m.name == "test_conical" and not s.m.has_pair and s.m.k_t == 0.0
    rng = np.random.default_rng(3)
    u = 2e-6 * rng.standard_normal((spec.n, 2))
    s.set_displacement(u)
    F = s.compute_forces() * spec.vol[:, None]  # [N]
    fd = fd_forces(s, u)
    assert np.abs(F).max() > 0
    assert np.abs(F - fd).max() / np.abs(fd).max() <= 1e-6
    # its energy is the closed form of its micromodulus, not bond-based PD's
    fam = spec.family
    i = fam.rows()
    xi = spec.x[fam.col] - spec.x[i]
    L = np.linalg.norm(xi, axis=1)
    y = xi + u[fam.col] - u[i]
    st = np.linalg.norm(y, axis=1) / L - 1
    w = (fam.beta * spec.vol[fam.col]).astype(np.float32).astype(np.float64)
    mat = spec.material
    c = mat.c_n * (1.5 - L / mat.delta)
    want = np.sum(spec.vol[i] * 0.25 * c * L * st**2 * w)
    s.set_displacement(u)
    got = s.energies()["strain"]
    assert got == pytest.approx(want, rel=1e-9)
    bb = Solver(spec, 1e-8, model="bond_based")
    bb.set_displacement(u)
    assert abs(bb.energies()["strain"] / got - 1) > 1e-2
    # and it steps: a free patch set expanding (v = 200 (x - x_c) [m/s]) conserves its energy
    s = Solver(spec, 0.2 * spec.material.stable_dt(), model="test_conical")
    s.set_velocity(200.0 * (spec.x - spec.x.mean(axis=0)))
    e0 = s.energies()
    s.step(200)
    e1 = s.energies()
    tot0 = e0["kinetic"] + e0["strain"]
    assert e1["strain"] > 0
    assert abs(e1["kinetic"] + e1["strain"] - tot0) <= 1e-3 * tot0


def test_the_python_api_runs_an_adr_scene_as_the_runner_does():
    """Simulation.from_scene on a quasi-static scene (time.solver: adr) steps with ADR, with
    the runner's fictitious step t_end / adr_steps, and converges (the residual falls)."""
    import yaml

    from cbpd_taichi import registry, schema
    from cbpd_taichi.simulation import Simulation

    raw = yaml.safe_load(registry.resolve("plate_hole").read_text())
    raw = schema.apply_overrides(raw, ["lattice.dx=0.001", "horizon.delta=0.003015", "time.adr_steps=400"])
    sc = schema.validate(raw, "plate_hole")
    sim = Simulation.from_scene(sc)
    assert sim.adr and sim.dt == pytest.approx(sc["time"]["t_end"] / 400)
    sim.step(20)
    r0 = sim.residual()["relative"]
    sim.run(sc["time"]["t_end"] / 2)
    assert sim.solver.n_steps == 200
    assert sim.residual()["relative"] < 0.5 * r0
    # the same steps as the solver's own ADR
    s = Solver(sim.spec, sim.dt)
    s.adr_step(200)
    assert np.array_equal(s.displacements(), sim.displacements())


def _coarse_plate(*sets):
    import yaml

    from cbpd_taichi import registry, schema

    raw = yaml.safe_load(registry.resolve("plate_hole").read_text())
    raw["time"].pop("adr_tol", None)  # only the sets' ADR tolerance
    base = ["lattice.dx=0.002", "horizon.delta=0.00603", "geometry.shapes.0.y=[-0.006, 0.056]"]
    base += ["time.t_end=100.0", "time.adr_steps=100", "output.frames=1", "output.history_every=10.0"]
    return schema.apply_overrides(raw, base + list(sets)), schema


@pytest.mark.parametrize(
    "sets, key, words",
    [
        (["time.solver=explicit", "time.adr_tol=1e-5"], "time.adr_tol", ("adaptive dynamic relaxation",)),
        (["time.adr_tol=0"], "time.adr_tol", ()),
        (["time.adr_tol=1.5"], "time.adr_tol", ()),
        (["time.adr_max_steps=500"], "time.adr_max_steps", ("add time.adr_tol",)),
        (["time.adr_tol=1e-5", "time.adr_max_steps=50"], "time.adr_max_steps", ("time.adr_max_steps >= 100",)),
    ],
)
def test_adr_tolerance_keys_are_checked(sets, key, words):
    raw, schema = _coarse_plate(*sets)
    with pytest.raises(schema.SceneFileError) as e:
        schema.validate(raw, "plate.yaml")
    assert e.value.key == key and "plate.yaml" in str(e.value)
    for w in words:
        assert w in str(e.value), str(e.value)


def test_adr_relaxes_to_its_tolerance_with_the_load_held(tmp_path):
    """time.adr_tol: after the loading steps the run relaxes with the moved rows held (their
    displacement stays the final one) until the relative residual is below the tolerance; a cap
    that stops it first says so (adr_converged false), and the relaxed state is the last frame."""
    import json

    from cbpd_taichi.run import Runner

    def run(name, *sets):
        raw, schema = _coarse_plate(*sets)
        sc = schema.validate(raw, "plate.yaml")
        Runner(sc, tmp_path / name, quiet=True).run()
        s = json.loads((tmp_path / name / "summary.json").read_text())
        states = sorted((tmp_path / name / "states").glob("state_*.npz"))
        with np.load(states[-1]) as z:
            return s, np.asarray(z["u"], float), len(states)

    s0, u0, n0 = run("load_only")
    assert s0["adr_converged"] is None and s0["n_steps"] == 100 and n0 == 1
    s1, u1, n1 = run("relaxed", "time.adr_tol=1e-5")
    assert s1["adr_converged"] is True and s1["residual_relative"] <= 1e-5 < s0["residual_relative"]
    assert s1["adr_load_steps"] == 100 and s1["n_steps"] == 100 + s1["adr_relax_steps"] > 100
    assert s1["adr_max_steps"] == 2000 and n1 == 2  # the loaded state and the relaxed one
    raw, schema = _coarse_plate()
    spec = build_specimen(schema.validate(raw, "plate.yaml"))
    moved = spec.vgroup >= 0
    assert np.array_equal(u1[moved, 1], u0[moved, 1])  # the rows held where the loading left them
    assert np.abs(u1[moved, 1]).max() == pytest.approx(100 * 2.7541e-7, rel=1e-9)  # 100 steps of 1 s
    s2, _, _ = run("capped", "time.adr_tol=1e-12", "time.adr_max_steps=130")
    assert s2["adr_converged"] is False and s2["n_steps"] == 130 and s2["residual_relative"] > 1e-12


ONE_FILE_MODEL = '''"""A model in one file: bond-based PD with its own calibration and failure energy."""

import math

import taichi as ti

from cbpd_taichi import models
from cbpd_taichi.models import bonds


@models.register
@ti.data_oriented
class OneFile(bonds.BondModel):
    name = "test_one_file"
    label = "one-file bond-based (test)"

    @classmethod
    def fixed_nu(cls, plane):
        return 0.25 if plane == "strain" else 1.0 / 3.0

    @classmethod
    def calibrate(cls, mat, lam, mu):
        return 12.0 * (lam + mu) / (math.pi * mat.thickness * mat.delta**3), 0.0, "rotation"

    @ti.func
    def failure_energy(self, s, il, q):
        return 0.5 * self.c_n * s * s

    @ti.func
    def internal(self, p, fail: ti.template(), src: ti.template(), dt, vh: ti.template()):
        sv = self.s
        f = ti.Vector([0.0, 0.0], self.real)
        e_diss = ti.cast(0.0, self.real)
        up = src[p]
        for b in range(sv.ref.row_ptr[p], sv.ref.row_ptr[p + 1]):
            if sv.state.bond[b] != 0:
                j, xi, eta, y = bonds.bond(sv, b, src, up)
                il = sv.ref.ilen[b]
                s, sl = bonds.stretch(xi, eta, y, il)
                w = bonds.weight(sv, b)
                broke = False
                if ti.static(fail):
                    if sv.state.bond[b] == 1 and self.breaks(self.failure_energy(s, il, 0.0), s, il):
                        sv.state.bond[b] = ti.u8(0)
                        e_diss += 0.25 * self.c_n * s * s * w / il
                        broke = True
                if not broke:
                    f += self.c_n * w * sl * y
        return f, e_diss

    @ti.func
    def strain_density(self, p):
        return self.stretch_density(p)
'''


def test_a_model_from_one_file_runs_from_a_scene_yaml(tmp_path, monkeypatch):
    """A new model is one file: its class and its ``register`` call. Imported, a scene YAML
    selects it by name (material.model) and the runner runs it: calibration, checks, sizing,
    kernels, observables, no edit anywhere else."""
    import importlib
    import json

    from cbpd_taichi import registry, schema
    from cbpd_taichi.run import Runner

    yaml_text = (DATA / "tiny.yaml").read_text().replace("nu: 0.2,", "model: test_one_file, nu: 0.25,")
    (tmp_path / "one.yaml").write_text(yaml_text)
    with pytest.raises(schema.SceneFileError, match="test_one_file"):  # not yet a model
        registry.load(str(tmp_path / "one.yaml"))
    (tmp_path / "my_model.py").write_text(ONE_FILE_MODEL)
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        importlib.import_module("my_model")
        assert "test_one_file" in models.scene_names()
        _, sc = registry.load(str(tmp_path / "one.yaml"))
        assert sc["material"]["model"] == "test_one_file"
        from cbpd_taichi import sizing

        assert sizing.estimate(sc)["bytes_solver"] > 0
        Runner(sc, tmp_path / "run", quiet=True).run()
    finally:
        models.MODELS.pop("test_one_file", None)
        monkeypatch.delitem(__import__("sys").modules, "my_model", raising=False)
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["n_steps"] > 0 and s["broken_bonds"] > 0, s
    # (its crude dissipation booking may leave the energy balance open: status energy_error)
    assert s["status"] in ("completed", "energy_error"), s["status"]
    import yaml

    assert yaml.safe_load((tmp_path / "run" / "config.yaml").read_text())["material"]["model"] == "test_one_file"
    mat = sc["material"]
    lam_mu = mat["E"] / (2 * (1 + 0.25)) * (1 + 2 * 0.25 / (1 - 2 * 0.25))  # lambda' + mu, plane strain
    h, d = mat["thickness"], 3 * sc["lattice"]["dx"]
    assert s["material"]["c_n"] == pytest.approx(12 * lam_mu / (np.pi * h * d**3), rel=1e-12)  # its calibration


@pytest.mark.slow
def test_every_model_gives_the_stored_state_hashes():
    """Bitwise the same results as before the models owned their parameters, fields and failure
    energy: the hashes of tests/data/model_hashes.json, written by tests/model_hashes.py on the
    code before (commit 5143797)."""
    import json

    import model_hashes

    stored = json.loads((DATA / "model_hashes.json").read_text())
    want = {k: v for k, v in stored.items() if not k.startswith("_")}
    got = model_hashes.all_hashes()
    # the same code gives other last bits on another CPU (the JIT's code for the host): one of the
    # stored CPU kinds must match exactly; a change of the results matches none
    assert got in want.values(), (
        f"the state hashes match none of the stored CPU kinds {sorted(want)} ({model_hashes.cpu_kind()}); "
        "on a new kind of CPU, check on another that the code gives the stored hashes, then add "
        "`python tests/model_hashes.py` for this one"
    )
