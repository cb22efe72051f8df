"""The Taichi solver: fields and the time step as an ordered list of kernels.

Reference data (positions, volumes, CSR families, weights) are allocated once
from a :class:`~cbpd_taichi.specimen.Specimen`; the changing state is the
displacement, velocity, acceleration, bond status and the per-particle sums of
the bond-pair term. ``ti.init`` must have been called (see
:func:`cbpd_taichi.init`); the precision of every real field is Taichi's
``default_fp``.

The model (``material.model``) is a class of ``cbpd_taichi.models``, one file per model
with its equations: the conjugated-bond model in its O(N) form (``models/cbpd.py``),
bond-based PD (``models/bond_based.py``) and the paper's Algorithm 1
(``models/algorithm1.py``). The solver's kernels call the model's ``ti.func``s under
``ti.static`` (inlined, so the bond loops still vectorise); the loads are
``cbpd_taichi.loads``, adaptive dynamic relaxation ``cbpd_taichi.adr`` and the observables
``cbpd_taichi.observables``.

A velocity-Verlet step (``step``)::

    v_{n+1/2} = v_n + dt/2 a_n, prescribed velocities at t + dt/2    (``_kd``)
    u_{n+1} = u_n + dt v_{n+1/2}
    model first pass (CBPD: failure, bond-pair sums)                   (``model.first_pass``)
    a_{n+1} = (f_int(u_{n+1}) + b(t + dt)) / rho                       (``_forces_kick``)
    v_{n+1} = v_{n+1/2} + dt/2 a_{n+1}, prescribed velocities at t + dt

with the first half of the next step fused into the force kernel.

The models' energies and forces are in their files (``models/cbpd.py`` for the
conjugated-bond model's rotation and stretch forms).
"""

import numpy as np
import taichi as ti

from . import forces, layout, models
from .adr import ADR
from .loads import Loads
from .observables import Observables
from .specimen import Specimen

#: the specimen's load arrays that events change (``set``, ``pin``), kept in checkpoints
_LOAD_ARRAYS = ("vgroup", "vmask", "vamp", "bamp", "brad")


def _spirv_arch() -> bool:
    return str(ti.lang.impl.current_cfg().arch).split(".")[-1] in ("vulkan", "metal", "opengl", "gles")


def backend_problem(model: str) -> str | None:
    """Why ``model`` cannot run on the started Taichi back end and precision (None: it can)."""
    problem = models.get(model).spirv_f64_problem
    if problem and _spirv_arch() and ti.lang.impl.get_runtime().default_fp == ti.f64:
        return problem
    return None


@ti.data_oriented
class Reference:
    """The specimen's fixed data on the device: the reference configuration and its bonds,
    uploaded once from a :class:`~cbpd_taichi.specimen.Specimen` and never written by a step
    (what Newton calls the ``Model``). The kernels read it as ``solver.ref.<name>``.

    * ``X`` (n,) vec2 reference positions [m]; ``vol`` (n,) volumes [m^3] (the density is the
      solver's ``rho``, a Python float compiled into the kernels)
    * the families in CSR form: ``row_ptr`` (n+1,) i32, particle i's bonds are
      ``row_ptr[i] .. row_ptr[i+1] - 1``; ``col`` (n_bonds,) i32 the neighbour j of each bond;
      ``rev`` (n_bonds,) i32 the reverse bond (j's bond to i)
    * ``wgt`` (n_bonds,) f32 the bond weight w_ij = beta_ij V_j [m^3] (beta the partial-area
      factor; f32: the step is memory bound, and the same values serve energy, forces and the
      calibration checks)
    * ``xi`` (n_bonds,) vec2 the reference bond vectors xi = X_j - X_i [m] (a contiguous load
      instead of a gather of X_j in the bond loops); ``ilen`` (n_bonds,) 1 / |xi| [1/m]

    Scalar fields are padded to a multiple of 8 bytes (``cbpd_taichi.layout``: Taichi 1.7 on
    SPIR-V overlaps fields otherwise); their NumPy views (``layout.get``) stay at n (n_bonds)
    elements.
    """

    def __init__(self, spec: Specimen, real):
        n, nb = spec.n, spec.family.n_bonds
        self.n_bonds, self.real = nb, real
        nbb = max(nb, 1)
        self.X = ti.Vector.field(2, real, n)
        self.vol = layout.scalar(real, n)
        self.row_ptr = layout.scalar(ti.i32, n + 1)
        self.col = layout.scalar(ti.i32, nbb)
        self.wgt = layout.scalar(ti.f32, nbb)
        self.xi = ti.Vector.field(2, real, nbb)
        self.ilen = layout.scalar(real, nbb)
        self.rev = layout.scalar(ti.i32, nbb)

    def upload(self, spec: Specimen):
        """The specimen's arrays into the fields (in the solver's precision)."""
        f = spec.family
        rt = np.float64 if self.real == ti.f64 else np.float32
        self.X.from_numpy(spec.x.astype(rt))
        layout.put(self.vol, spec.vol.astype(rt))
        layout.put(self.row_ptr, f.row_ptr.astype(np.int32))
        if self.n_bonds:
            layout.put(self.col, f.col.astype(np.int32))
            layout.put(self.wgt, (f.beta * spec.vol[f.col]).astype(np.float32))
            xi = spec.x[f.col] - spec.x[f.rows()]
            self.xi.from_numpy(xi.astype(rt))
            layout.put(self.ilen, (1.0 / np.sqrt(np.einsum("ij,ij->i", xi, xi))).astype(rt))
            layout.put(self.rev, f.rev.astype(np.int32))


@ti.data_oriented
class State:
    """What a step changes (what Newton calls the ``State``): the solver's time-varying
    fields, read and written by the kernels as ``solver.state.<name>``. A checkpoint holds
    them (``Solver.get_state``) with the model's and the ADR's own.

    * ``u`` (n,) vec2 displacements [m]; ``v`` velocities [m/s]; ``acc`` accelerations [m/s^2]
    * ``bond`` (n_bonds,) u8 the bond status: 0 broken, 1 intact, 3 intact and unbreakable (an
      end in a no-fail zone), 2 broken during the current kernel (its energy not yet booked)
    * ``W`` (n,) strain-energy density [J/m^3]; ``work`` (n,) f64 external work [J];
      ``diss`` (n,) f64 energy dissipated by broken bonds [J]; ``bext`` (n,) vec2 the
      body-force density of the current step [N/m^3]
    * ``damage_f`` (n,) the observables' per-particle output: the damage D [-] (``damage``) or
      the largest bond energy over w_c [-] (``bond_energy_ratio``), whichever was asked last
      (the name is kept: checkpoints store it)
    * ``u2`` (n,) the second displacement buffer of the fused step [m] (the force kernel reads
      the neighbours' displacements from one buffer and drifts into the other); (1,) for a
      model that is not fused
    * ``vh`` and ``vh2`` (n,) the half-step velocities v_{n+1/2} [m/s] of the displacement in
      ``u`` and in ``u2``, for a model that breaks bonds in its force kernel
      (``needs_vhalf``: it books a broken bond's energy from the bond at the step's start,
      u_n = u - dt v_half, and the kernel overwrites ``v``); else (1,)
    * ``fc`` (n,) vec2 the force terms' density (contact, impactors) of the current step
      [N/m^3], (1,) without terms (allocated by the solver once its terms are known)
    """

    def __init__(self, n: int, n_bonds: int, real, *, fused: bool, needs_vhalf: bool):
        nbb = max(n_bonds, 1)
        self.u = ti.Vector.field(2, real, n)
        self.v = ti.Vector.field(2, real, n)
        self.acc = ti.Vector.field(2, real, n)
        self.bond = layout.scalar(ti.u8, nbb)
        self.W = layout.scalar(real, n)
        self.work = ti.field(ti.f64, n)
        self.diss = ti.field(ti.f64, n)
        self.damage_f = layout.scalar(real, n)
        self.bext = ti.Vector.field(2, real, n)
        self.u2 = ti.Vector.field(2, real, n if fused else 1)
        nv = n if needs_vhalf else 1
        self.vh = ti.Vector.field(2, real, nv)
        self.vh2 = ti.Vector.field(2, real, nv)
        self.fc = None


#: the fields of ``Reference`` and ``State`` that ``Solver`` also gives as attributes of its own
#: (``solver.u`` is ``solver.state.u``), for scripts and tests; kernels name the object
REF_FIELDS = ("X", "vol", "row_ptr", "col", "wgt", "xi", "ilen", "rev")
STATE_FIELDS = ("u", "v", "acc", "W", "work", "diss", "damage_f", "bext", "u2", "vh", "vh2", "fc")


def _alias(part: str, name: str) -> property:
    """A read-only attribute of the solver that is ``solver.<part>.<name>``."""
    return property(lambda self: getattr(getattr(self, part), name), doc=f"``{part}.{name}``")


@ti.data_oriented
class Solver:
    """Explicit velocity-Verlet solver for conjugated-bond peridynamics.

    Its data, in two objects: ``ref`` the specimen's fixed data (:class:`Reference`: positions,
    volumes, the families and their bond vectors and weights) and ``state`` what a step changes
    (:class:`State`: displacements, velocities, accelerations, the bond status, the energy
    accounting, the step's buffers). The kernels name the object they read
    (``self.ref.xi[b]``, ``self.state.u[j]``); the solver also gives each field as an attribute
    of its own for scripts (``solver.u`` is ``solver.state.u``, ``solver.X`` is ``solver.ref.X``;
    the bond status is ``solver.state.bond``). ``n``, ``n_bonds``, ``rho`` [kg/m^3] and ``real``
    (the precision) are plain attributes.

    And the parts: ``m`` the model instance (``model`` is its registry name; its parameters
    ``m.c_n``, ``m.k_t``, ``m.w_c``, ... and its own fields, e.g. the O(N) model's bond-pair
    sums ``m.A``, ``m.Sp``), ``loads`` the load fields, ``adr`` the ADR state, ``obs`` the
    observable kernels, ``terms`` the force terms (contact, impactors). The parts read the
    solver's data as ``self.s.ref.<name>`` and ``self.s.state.<name>`` (the model,
    ``Observables``) or ``self.sv.ref.<name>`` and ``self.sv.state.<name>`` (``ADR``, the force
    terms).
    """

    # every field of ``ref`` and ``state`` as an attribute of the solver (REF_FIELDS,
    # STATE_FIELDS), for scripts and tests; the kernels name the object
    X, vol, row_ptr, col = (_alias("ref", k) for k in ("X", "vol", "row_ptr", "col"))
    wgt, xi, ilen, rev = (_alias("ref", k) for k in ("wgt", "xi", "ilen", "rev"))
    u, v, acc, W, work, diss = (_alias("state", k) for k in ("u", "v", "acc", "W", "work", "diss"))
    damage_f, bext, u2, vh, vh2, fc = (_alias("state", k) for k in ("damage_f", "bext", "u2", "vh", "vh2", "fc"))

    def __init__(self, spec: Specimen, dt: float, *, model: str | None = None):
        self.spec = spec
        mat = spec.material
        self.model = model or mat.model  # a name in the registry (cbpd_taichi.models.names())
        model_cls = models.get(self.model)
        self.real = ti.lang.impl.get_runtime().default_fp
        # SPIR-V back ends lack f64 transcendental functions
        self.spirv = _spirv_arch()
        problem = backend_problem(self.model)
        if problem:
            raise ValueError(problem)
        self.dt = float(dt)
        self.t = 0.0
        self.n_steps = 0
        n, nb = spec.n, spec.family.n_bonds
        self.n, self.n_bonds = n, nb
        self.rho = float(mat.rho)
        r = self.real
        # the specimen's fixed data and the changing state, each an object of its own (the
        # kernels read ``self.ref.<name>`` and ``self.state.<name>``)
        self.ref = Reference(spec, r)
        self.state = State(n, nb, r, fused=model_cls.fused, needs_vhalf=model_cls.needs_vhalf)
        # the parts: the model (its parameters and its own fields, e.g. the O(N) model's sums
        # ``m.A``, ``m.Sp`` and ``m.fs``)
        self.m = model_cls(self)
        self.loads = Loads(spec, self.ref.X, r, self.spirv)
        self.adr = ADR(self)
        self.obs = Observables(self)
        # the force terms beside the bond model (``cbpd_taichi.forces``: contact, impactors),
        # their force density fc [N/m^3] of the current step; none: no fc, kernels without it
        self.terms = forces.build_terms(self, spec)
        self.has_terms = bool(self.terms)
        self.state.fc = ti.Vector.field(2, r, n if self.has_terms else 1)
        self._sums_current = False  # the model's sums are of the current displacement
        # a hook around each kernel launch of ``step`` (None: the kernels are called directly):
        # see ``launch``; benchmarks/roofline.py times each kernel of a step with it
        self.kernel_hook = None
        self._upload()

    # ------------------------------------------------------------------ setup
    def _upload(self):
        self.ref.upload(self.spec)
        if self.n_bonds:
            layout.put(self.state.bond, self._initial_state())
        self.loads.upload(self.spec)
        self.reset_state()

    def _initial_state(self) -> np.ndarray:
        s, f = self.spec, self.spec.family
        unbreakable = s.nofail[f.rows()] | s.nofail[f.col]
        return np.where(s.cut, 0, np.where(unbreakable, 3, 1)).astype(np.uint8)

    def reset_state(self):
        """Zero displacement, velocity and accumulators; restore the initial bonds; set the
        initial velocity ``spec.v0`` [m/s], whose kinetic energy sum 1/2 rho vol |v0|^2 [J] is
        booked as external work done at t = 0 (so the energy balance closes)."""
        if self.spec.mutable_loads:  # the loads as the scene gives them (events change them)
            if not hasattr(self, "_loads0"):
                self._loads0 = {k: np.array(getattr(self.spec, k)) for k in (*_LOAD_ARRAYS, "nofail")}
            for k, a in self._loads0.items():
                getattr(self.spec, k)[...] = a
            self.loads.upload(self.spec)
        for fld in (self.state.u, self.state.v, self.state.acc, self.state.bext):
            fld.fill(0)
        for fld in (self.state.work, self.state.diss, self.state.W):
            fld.fill(0)
        self.m.reset()
        v0 = np.asarray(self.spec.v0, np.float64)
        if v0.any():
            rt = np.float64 if self.real == ti.f64 else np.float32
            self.state.v.from_numpy(v0.astype(rt))
            vol = np.asarray(self.spec.vol, np.float64)
            self.state.work.from_numpy(0.5 * self.rho * vol * (v0 * v0).sum(axis=1))

        if self.n_bonds:
            layout.put(self.state.bond, self._initial_state())
        self.t = 0.0
        self.n_steps = 0
        for term in self.terms:
            term.reset()
        self._initial_forces()

    def _initial_forces(self):
        self.geometry_pass(fail=False)
        self._apply_terms(self.state.u, book=False)
        self._forces_only()

    def _apply_terms(self, src, book: bool = True):
        """The force terms' density of the displacement ``src`` into ``fc`` (``forces``)."""
        for k, term in enumerate(self.terms):
            term.apply(src, k == 0, book, self.dt)

    def launch(self, name: str, kernel, *args):
        """Run one kernel of a step: ``kernel(*args)``, or with ``kernel_hook`` set,
        ``kernel_hook(name, lambda: kernel(*args))`` (its result returned). ``name`` is the
        kernel's attribute path from the solver: ``"_kick_drift"``, the model's first pass
        (``"m._sums"``, ``"m._pairs"``), ``"_forces_kick"``, ``"_copy"``. The hook is the one
        way to wrap a step's kernels (a timer, a counter); it must call ``launch()`` once."""
        if self.kernel_hook is None:
            return kernel(*args)
        return self.kernel_hook(name, lambda: kernel(*args))

    def sums_stale(self):
        """Mark the model's sums as not those of the current displacement (after ``u``
        was changed outside ``step``)."""
        self._sums_current = False

    # ------------------------------------------------------------------ kernels
    @ti.kernel
    def _kick_drift(self, dt: ti.f64, t_half: ti.f64):
        """Half kick v += dt/2 a, prescribed velocities at t + dt/2, drift u += dt v;
        the reference rotation psi moves to the mean bond rotation (docs/theory.md, "The exact
        O(N) form of the bond-pair term", finite rotations)."""
        for i in range(self.n):
            self._kd(i, self.state.v[i], self.state.acc[i], dt, t_half, self.state.u, self.state.u, self.state.vh)

    @ti.func
    def _kd(self, i, v0, a0, dt, t_half, src: ti.template(), dst: ti.template(), vdst: ti.template()):
        """The first half of a velocity-Verlet step for particle i from v0, a0, drifting
        src[i] into dst[i] and keeping v_half in vdst[i] where the model needs it (see
        ``_kick_drift``; also fused into the end of the previous step)."""
        vi = v0 + 0.5 * dt * a0
        g = self.loads.vgroup[i]
        if g >= 0:
            m = self.loads.vmask[i]
            vset = self.loads.vamp[i] * self.loads.factor(g, t_half)
            vnew = (1 - m) * vi + m * vset
            # work done by the constraint in this half step, booked so that the constrained
            # components' kinetic energy closes exactly with the trapezoidal work of the other
            # forces on them: 1/2 m (v_half^2 - v_n^2) - m dt/2 a_n . v_half (also for a
            # velocity that jumps, as an impact at t = 0; the impulse times v_half would
            # book 1/2 m |v_half - v_n|^2 more per half step)
            self.state.work[i] += (
                self.rho * self.ref.vol[i] * (m * (0.5 * (vnew * vnew - v0 * v0) - 0.5 * dt * a0 * vnew)).sum()
            )
            vi = vnew
        self.state.v[i] = vi
        if ti.static(self.m.needs_vhalf):
            vdst[i] = vi
        dst[i] = src[i] + dt * vi
        self.m.kd_extra(i)

    @ti.kernel
    def _forces_only(self):
        """Accelerations of the current state, no failure (initial state, tests)."""
        for p in range(self.n):
            f, _ = self.m.internal(p, False, self.state.u, 0.0, self.state.vh)
            self.m.after_force(p)
            self.state.bext[p] = self.loads.body_force(p, 0.0, self.state.u)
            ftot = f + self.state.bext[p]
            if ti.static(self.has_terms):
                ftot = ftot + self.state.fc[p]
            self.state.acc[p] = ftot / self.rho

    @ti.kernel
    def _forces_kick(
        self,
        dt: ti.f64,
        t_new: ti.f64,
        fail: ti.template(),
        drift: ti.i32,
        t_next: ti.f64,
        src: ti.template(),
        dst: ti.template(),
        vsrc: ti.template(),
        vdst: ti.template(),
    ):
        """Internal forces of the displacement ``src``, bond failure, external loads at
        t + dt, second half kick; with ``drift``, at once the first half of the next
        step (``_kd`` at t_next = t + 3 dt / 2) into ``dst`` (another buffer: the
        neighbours' displacements are read from src)."""
        for p in range(self.n):
            f = ti.Vector([0.0, 0.0], self.real)
            e_diss = ti.cast(0.0, self.real)
            f, e_diss = self.m.internal(p, fail, src, dt, vsrc)
            self.state.diss[p] += self.ref.vol[p] * e_diss
            self.m.after_force(p)
            b_new = self.loads.body_force(p, t_new, src)
            vh = self.state.v[p]
            # trapezoidal work of the external body force over the drift dt * v_half
            self.state.work[p] += 0.5 * dt * self.ref.vol[p] * (self.state.bext[p] + b_new).dot(vh)
            self.state.bext[p] = b_new
            ftot = f + b_new
            if ti.static(self.has_terms):
                # the force terms (contact, impactors) of src, computed before this kernel
                ftot = ftot + self.state.fc[p]
            a = ftot / self.rho
            self.state.acc[p] = a
            vi = vh + 0.5 * dt * a
            g = self.loads.vgroup[p]
            if g >= 0:
                m = self.loads.vmask[p]
                vset = self.loads.vamp[p] * self.loads.factor(g, t_new) * m
                vnew = (1 - m) * vi + vset
                # the second half step's constraint work (see ``_kd``):
                # 1/2 m (v_{n+1}^2 - v_half^2) - m dt/2 a_{n+1} . v_half
                self.state.work[p] += (
                    self.rho * self.ref.vol[p] * (m * (0.5 * (vnew * vnew - vh * vh) - 0.5 * dt * a * vh)).sum()
                )
                vi = vnew
            self.state.v[p] = vi
            if ti.static(self.m.fused):
                if drift:
                    self._kd(p, vi, a, dt, t_next, src, dst, vdst)

    # ------------------------------------------------------------------ public
    def geometry_pass(self, fail: bool = False):
        """The model's first pass on the current state (CBPD: bond rotations and sums)."""
        self._sums_current = True
        self.m.first_pass(fail, self.dt, self.state.u)

    @ti.kernel
    def _copy(self, src: ti.template(), dst: ti.template()):
        for i in range(self.n):
            dst[i] = src[i]

    def step(self, n: int = 1, *, fail: bool = True):
        """Advance ``n`` time steps of size ``dt`` [s] (velocity Verlet).

        The first half of each step after the first (kick, prescribed velocities,
        drift) is fused into the force kernel of the step before, which reads the
        displacements from one buffer and drifts them into the other: a step is one
        kernel for bond-based PD and two for the O(N) model. (The Algorithm-1
        reference, not fused, keeps three.)"""
        dt = self.dt
        terms = self.terms
        if not self.m.fused:
            for _ in range(n):
                for term in terms:
                    term.begin(dt, self.t)
                self.launch("_kick_drift", self._kick_drift, dt, self.t + 0.5 * dt)
                self.m.first_pass(bool(fail), dt, self.state.u)
                self._apply_terms(self.state.u)
                args = (dt, self.t + dt, bool(fail), 0, 0.0, self.state.u, self.state.u, self.state.vh, self.state.vh)
                self.launch("_forces_kick", self._forces_kick, *args)
                for term in terms:
                    term.end(dt, self.t + dt, False)
                self.t += dt
                self.n_steps += 1
            self._sums_current = self._sums_current or n > 0
            return
        if n < 1:
            return
        for term in terms:
            term.begin(dt, self.t)
        self.launch("_kick_drift", self._kick_drift, dt, self.t + 0.5 * dt)
        cur, nxt = self.state.u, self.state.u2
        vcur, vnxt = self.state.vh, self.state.vh2
        for k in range(n):
            self.m.first_pass(bool(fail), dt, cur)
            more = k < n - 1
            if terms:
                self._apply_terms(cur)
            # t_next as _kick_drift would compute it after self.t += dt (bitwise the same
            # whether or not steps are split across calls)
            args = (dt, self.t + dt, bool(fail), int(more), (self.t + dt) + 0.5 * dt, cur, nxt, vcur, vnxt)
            self.launch("_forces_kick", self._forces_kick, *args)
            for term in terms:
                term.end(dt, self.t + dt, more)
            self.t += dt
            self.n_steps += 1
            if more:
                cur, nxt = nxt, cur
                vcur, vnxt = vnxt, vcur
        if cur is not self.state.u:
            self.launch("_copy", self._copy, cur, self.state.u)
        self._sums_current = True

    def adr_step(self, n: int = 1):
        """``n`` steps of adaptive dynamic relaxation (``cbpd_taichi.adr``)."""
        self.adr.step(n)

    def residual(self) -> dict:
        """Force residual of the current state (``ADR.residual``)."""
        return self.adr.residual()

    def compute_forces(self) -> np.ndarray:
        """Force densities [N/m^3] of the current displacement (no failure), (n, 2)."""
        self.geometry_pass(fail=False)
        self._apply_terms(self.state.u, book=False)
        self._forces_only()
        f = self.state.acc.to_numpy().astype(np.float64) * self.rho - self.state.bext.to_numpy()
        return f - self.state.fc.to_numpy() if self.has_terms else f

    def _current_strain_energy(self):
        if not self._sums_current:
            self.geometry_pass()
        self.obs.strain_energy()

    def energies(self) -> dict:
        """Kinetic, strain, external work, dissipated [J]; ``broken_bonds``, the bonds (each pair
        once) broken since t = 0, and ``precrack_bonds``, the bonds the pre-cracks cut (broken
        from the start, not in ``broken_bonds``)."""
        self._current_strain_energy()
        e = self.obs.energies()
        precrack = int(self.spec.cut.sum()) // 2
        out = {
            "kinetic": float(e[0]),
            "strain": float(e[1]),
            "external_work": float(e[2]),
            "dissipated": float(e[3]),
            "broken_bonds": int(round(e[4])) // 2 - precrack,
            "precrack_bonds": precrack,
            **{k: 0.0 for k in forces.ENERGY_KEYS},
        }
        for term in self.terms:  # contact and impactors: their energies, an impactor's work
            for k, v in term.energies().items():
                out["external_work" if k == "impactor_work" else k] += v
        return out

    def history_extra(self) -> dict:
        """The force terms' history columns, ``{name: (unit, value)}`` (impactors' position [m],
        velocity [m/s] and contact force [N])."""
        out = {}
        for term in self.terms:
            out.update(term.history())
        return out

    def terms_summary(self) -> dict:
        """The force terms' part of ``summary.json`` (``contact``, ``impactors``)."""
        out = {}
        for term in self.terms:
            out.update(term.summary())
        return out

    def bond_energy_ratio(self) -> np.ndarray:
        """Per particle, the largest w_bond / w_c of its intact bonds (1 = about to break)."""
        self.geometry_pass()
        self.obs.bond_ratio()
        return layout.get(self.state.damage_f)

    def damage(self) -> np.ndarray:
        """Damage D in [0, 1] per particle (paper Eq. 43), (n,)."""
        self.obs.damage()
        return layout.get(self.state.damage_f)

    def positions(self) -> np.ndarray:
        return self.spec.x + self.state.u.to_numpy()

    def displacements(self) -> np.ndarray:
        return self.state.u.to_numpy()

    def velocities(self) -> np.ndarray:
        return self.state.v.to_numpy()

    def strain_energy_density(self) -> np.ndarray:
        """Strain-energy density of the current displacement [J/m^3], (n,)."""
        self._current_strain_energy()
        return layout.get(self.state.W)

    def bond_state(self) -> np.ndarray:
        return self.state.bond.to_numpy()[: self.n_bonds].astype(bool)

    def set_displacement(self, u: np.ndarray):
        self._sums_current = False
        self.state.u.from_numpy(np.ascontiguousarray(u, dtype=self.state.u.to_numpy().dtype))

    def set_velocity(self, v: np.ndarray):
        self.state.v.from_numpy(np.ascontiguousarray(v, dtype=self.state.v.to_numpy().dtype))

    # ------------------------------------------------------------------ checkpoints
    # the solver's mutable fields, then the ADR state's (their names in a checkpoint)
    # (the model's own, ``m.state_fields``, after the ADR's: the O(N) model's "A" and "Sp")
    _STATE_FIELDS = ("u", "v", "acc", "state", "W", "work", "diss", "bext", "damage_f")
    _ADR_FIELDS = ("lam", "fcur", "fold")

    def _state_fields(self) -> dict:
        """Checkpoint name -> field, for everything a step reads besides the reference data
        (the bond status ``state.bond`` under its old name "state")."""
        d = {k: getattr(self.state, "bond" if k == "state" else k) for k in self._STATE_FIELDS}
        d.update({k: getattr(self.adr, k) for k in self._ADR_FIELDS})
        d.update({k: getattr(self.m, k) for k in self.m.state_fields})
        return d

    def get_state(self) -> dict:
        """The complete mutable state as NumPy arrays (exact copies of the fields) and
        scalars: everything a step reads besides the reference data built from the
        specimen, so that ``set_state`` on a fresh Solver of the same specimen continues
        bitwise like the original."""
        d = {k: layout.get(f) for k, f in self._state_fields().items()}
        d["t"] = np.float64(self.t)
        d["n_steps"] = np.int64(self.n_steps)
        d["dt"] = np.float64(self.dt)
        d["n"] = np.int64(self.n)
        d["n_bonds"] = np.int64(self.n_bonds)
        d["model"] = np.array(self.model)
        d["real"] = np.array("f64" if self.real == ti.f64 else "f32")
        d["adr_ready"] = np.int8(self.adr.ready)
        d["adr_first"] = np.int8(self.adr.first)
        for term in self.terms:
            d.update(term.state())
        if self.spec.mutable_loads:  # events changed them (cbpd_taichi/events.py)
            for k in _LOAD_ARRAYS:
                d[f"loads_{k}"] = np.array(getattr(self.spec, k))
            d["loads_nofail"] = np.array(self.spec.nofail)
        return d

    def set_state(self, d: dict):
        """Restore a state from ``get_state`` (of a Solver of the same specimen, model,
        precision and dt); raises ValueError on any mismatch before changing anything."""
        real = "f64" if self.real == ti.f64 else "f32"
        checks = (("model", self.model), ("real", real))
        for k, want in checks:
            if str(d[k]) != want:
                raise ValueError(f"state {k} is {str(d[k])!r}, this solver has {want!r}")
        for k, want in (("n", self.n), ("n_bonds", self.n_bonds)):
            if int(d[k]) != want:
                raise ValueError(f"state {k} = {int(d[k])}, this solver has {want}")
        if float(d["dt"]) != self.dt:
            raise ValueError(f"state dt = {float(d['dt'])!r} s, this solver has dt = {self.dt!r} s")
        arrays = {}
        fields = self._state_fields()
        for k, fld in fields.items():
            want = layout.get(fld)
            a = np.asarray(d[k])
            if a.shape != want.shape or a.dtype != want.dtype:
                raise ValueError(f"state field {k}: {a.dtype}{a.shape}, this solver has {want.dtype}{want.shape}")
            arrays[k] = np.ascontiguousarray(a)
        for k, a in arrays.items():
            layout.put(fields[k], a)
        self._sums_current = False
        self.t = float(d["t"])
        self.n_steps = int(d["n_steps"])
        self.adr.ready = bool(int(d["adr_ready"]))
        self.adr.first = bool(int(d["adr_first"]))
        for term in self.terms:
            term.set_state(d)
        if self.spec.mutable_loads:
            for k in _LOAD_ARRAYS:
                getattr(self.spec, k)[...] = d[f"loads_{k}"]
            self.spec.nofail[...] = d["loads_nofail"]
            self.loads.upload(self.spec)
