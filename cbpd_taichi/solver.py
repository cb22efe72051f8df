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
class Solver:
    """Explicit velocity-Verlet solver for conjugated-bond peridynamics.

    Fields (shape, units):

    * ``X`` (n,) vec2 reference positions [m]; ``u`` displacements [m];
      ``v`` velocities [m/s]; ``acc`` accelerations [m/s^2]
    * ``vol`` (n,) volumes [m^3]; ``rho`` density [kg/m^3] (scalar)
    * ``row_ptr`` (n+1,) i32, ``col`` (n_bonds,) i32, ``wgt`` (n_bonds,) f32 w_ij = beta V_j [m^3],
      ``xi`` (n_bonds,) vec2 reference bond vectors [m], ``ilen`` 1/|xi| [1/m],
      ``rev`` (n_bonds,) i32 reverse bond, ``state`` (n_bonds,) u8: 0 broken, 1 intact,
      3 intact and unbreakable
    * ``u2`` (n,) the second displacement buffer of the fused step [m] (the force kernel
      reads the neighbours' displacements from one buffer and drifts into the other); ``vh``
      and ``vh2`` (n,) the half-step velocities v_{n+1/2} [m/s] of the displacement in ``u``
      and in ``u2``, kept only for a model that breaks bonds in its force kernel
      (``needs_vhalf``: it books a broken bond's energy from the bond at the step's start,
      u_n = u - dt v_half, and the kernel overwrites ``v``); else (1,)
    * ``W`` (n,) strain-energy density [J/m^3]; ``work`` (n,) external work [J];
      ``diss`` (n,) energy dissipated by broken bonds [J]; ``bext`` (n,) body-force
      density of the current step [N/m^3]; ``fc`` (n,) the force terms' density
      (contact, impactors) of the current step [N/m^3], (1,) without terms
    * ``damage_f`` (n,) the observables' per-particle output: the damage D [-]
      (``damage``) or the largest bond energy over w_c [-] (``bond_energy_ratio``),
      whichever was asked last (the name is kept: checkpoints store it)

    and the parts: ``m`` the model instance (``model`` is its registry name; its parameters
    ``m.c_n``, ``m.k_t``, ``m.w_c``, ... and
    its own fields, e.g. the O(N) model's bond-pair sums ``m.A``, ``m.Sp``), ``loads`` the
    load fields, ``adr`` the ADR state, ``obs`` the observable kernels. The parts read the
    solver's fields as ``self.s.<name>`` (the model, ``Observables``) or ``self.sv.<name>``
    (``ADR``).
    """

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
        self.X = ti.Vector.field(2, r, n)
        self.u = ti.Vector.field(2, r, n)
        self.v = ti.Vector.field(2, r, n)
        self.acc = ti.Vector.field(2, r, n)
        # scalar fields: a multiple of 8 bytes each (``cbpd_taichi.layout``: Taichi 1.7 on SPIR-V
        # overlaps fields otherwise); their NumPy views stay at n (n_bonds) elements
        nbb = max(nb, 1)
        self.vol = layout.scalar(r, n)
        self.row_ptr = layout.scalar(ti.i32, n + 1)
        self.col = layout.scalar(ti.i32, nbb)
        # neighbour volumes in f32 (the step is memory bound; the same values serve
        # energy, forces and calibration checks, so they stay consistent)
        self.wgt = layout.scalar(ti.f32, nbb)
        # reference bond vectors xi = X_j - X_i [m] (a contiguous load instead of a
        # gather of X_j in the bond loops) and their inverse lengths 1 / |xi| [1/m]
        self.xi = ti.Vector.field(2, r, max(nb, 1))
        self.ilen = layout.scalar(r, nbb)
        self.rev = layout.scalar(ti.i32, nbb)
        # bond state: 0 broken, 1 intact, 3 intact and unbreakable (an end in a no-fail
        # zone), 2 broken during the current kernel (its energy not yet booked)
        self.state = layout.scalar(ti.u8, nbb)
        self.W = layout.scalar(r, n)
        self.work = ti.field(ti.f64, n)
        self.diss = ti.field(ti.f64, n)
        self.damage_f = layout.scalar(r, n)
        self.bext = ti.Vector.field(2, r, n)
        # the parts: the model (its parameters and its own fields, e.g. the O(N) model's sums
        # ``m.A``, ``m.Sp`` and ``m.fs``)
        self.m = model_cls(self)
        # the other displacement buffer [m]: the force kernel of a step reads the
        # neighbours' displacements from one buffer and drifts them into the other
        self.u2 = ti.Vector.field(2, r, n if self.m.fused else 1)
        # half-step velocities v_{n+1/2} [m/s] of the displacement in u (vh) and in u2 (vh2),
        # for a model that breaks bonds in the force kernel (which overwrites v)
        nv = n if self.m.needs_vhalf else 1
        self.vh = ti.Vector.field(2, r, nv)
        self.vh2 = ti.Vector.field(2, r, nv)
        self.loads = Loads(spec, self.X, r, self.spirv)
        self.adr = ADR(self)
        self.obs = Observables(self)
        # the force terms beside the bond model (``cbpd_taichi.forces``: contact, impactors),
        # their force density fc [N/m^3] of the current step; none: no fc, kernels without it
        self.terms = forces.build_terms(self, spec)
        self.has_terms = bool(self.terms)
        self.fc = ti.Vector.field(2, r, n if self.has_terms else 1)
        self._sums_current = False  # the model's sums are of the current displacement
        # a hook around each kernel launch of ``step`` (None: the kernels are called directly):
        # see ``launch``; benchmarks/roofline.py times each kernel of a step with it
        self.kernel_hook = None
        self._upload()

    # ------------------------------------------------------------------ setup
    def _upload(self):
        s, f = self.spec, self.spec.family
        rt = np.float64 if self.real == ti.f64 else np.float32
        self.X.from_numpy(s.x.astype(rt))
        layout.put(self.vol, s.vol.astype(rt))
        layout.put(self.row_ptr, f.row_ptr.astype(np.int32))
        if self.n_bonds:
            layout.put(self.col, f.col.astype(np.int32))
            layout.put(self.wgt, (f.beta * s.vol[f.col]).astype(np.float32))
            xi = s.x[f.col] - s.x[f.rows()]
            self.xi.from_numpy(xi.astype(rt))
            layout.put(self.ilen, (1.0 / np.sqrt(np.einsum("ij,ij->i", xi, xi))).astype(rt))
            layout.put(self.rev, f.rev.astype(np.int32))
            layout.put(self.state, self._initial_state())
        self.loads.upload(s)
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
        for fld in (self.u, self.v, self.acc, self.bext):
            fld.fill(0)
        for fld in (self.work, self.diss, self.W):
            fld.fill(0)
        self.m.reset()
        v0 = np.asarray(self.spec.v0, np.float64)
        if v0.any():
            rt = np.float64 if self.real == ti.f64 else np.float32
            self.v.from_numpy(v0.astype(rt))
            vol = np.asarray(self.spec.vol, np.float64)
            self.work.from_numpy(0.5 * self.rho * vol * (v0 * v0).sum(axis=1))

        if self.n_bonds:
            layout.put(self.state, self._initial_state())
        self.t = 0.0
        self.n_steps = 0
        for term in self.terms:
            term.reset()
        self._initial_forces()

    def _initial_forces(self):
        self.geometry_pass(fail=False)
        self._apply_terms(self.u, book=False)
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
            self._kd(i, self.v[i], self.acc[i], dt, t_half, self.u, self.u, self.vh)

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
            self.work[i] += self.rho * self.vol[i] * (m * (0.5 * (vnew * vnew - v0 * v0) - 0.5 * dt * a0 * vnew)).sum()
            vi = vnew
        self.v[i] = vi
        if ti.static(self.m.needs_vhalf):
            vdst[i] = vi
        dst[i] = src[i] + dt * vi
        self.m.kd_extra(i)

    @ti.kernel
    def _forces_only(self):
        """Accelerations of the current state, no failure (initial state, tests)."""
        for p in range(self.n):
            f, _ = self.m.internal(p, False, self.u, 0.0, self.vh)
            self.m.after_force(p)
            self.bext[p] = self.loads.body_force(p, 0.0, self.u)
            ftot = f + self.bext[p]
            if ti.static(self.has_terms):
                ftot = ftot + self.fc[p]
            self.acc[p] = ftot / self.rho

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
            self.diss[p] += self.vol[p] * e_diss
            self.m.after_force(p)
            b_new = self.loads.body_force(p, t_new, src)
            vh = self.v[p]
            # trapezoidal work of the external body force over the drift dt * v_half
            self.work[p] += 0.5 * dt * self.vol[p] * (self.bext[p] + b_new).dot(vh)
            self.bext[p] = b_new
            ftot = f + b_new
            if ti.static(self.has_terms):
                # the force terms (contact, impactors) of src, computed before this kernel
                ftot = ftot + self.fc[p]
            a = ftot / self.rho
            self.acc[p] = a
            vi = vh + 0.5 * dt * a
            g = self.loads.vgroup[p]
            if g >= 0:
                m = self.loads.vmask[p]
                vset = self.loads.vamp[p] * self.loads.factor(g, t_new) * m
                vnew = (1 - m) * vi + vset
                # the second half step's constraint work (see ``_kd``):
                # 1/2 m (v_{n+1}^2 - v_half^2) - m dt/2 a_{n+1} . v_half
                self.work[p] += self.rho * self.vol[p] * (m * (0.5 * (vnew * vnew - vh * vh) - 0.5 * dt * a * vh)).sum()
                vi = vnew
            self.v[p] = vi
            if ti.static(self.m.fused):
                if drift:
                    self._kd(p, vi, a, dt, t_next, src, dst, vdst)

    # ------------------------------------------------------------------ public
    def geometry_pass(self, fail: bool = False):
        """The model's first pass on the current state (CBPD: bond rotations and sums)."""
        self._sums_current = True
        self.m.first_pass(fail, self.dt, self.u)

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
                self.m.first_pass(bool(fail), dt, self.u)
                self._apply_terms(self.u)
                args = (dt, self.t + dt, bool(fail), 0, 0.0, self.u, self.u, self.vh, self.vh)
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
        cur, nxt = self.u, self.u2
        vcur, vnxt = self.vh, self.vh2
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
        if cur is not self.u:
            self.launch("_copy", self._copy, cur, self.u)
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
        self._apply_terms(self.u, book=False)
        self._forces_only()
        f = self.acc.to_numpy().astype(np.float64) * self.rho - self.bext.to_numpy()
        return f - self.fc.to_numpy() if self.has_terms else f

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
        return layout.get(self.damage_f)

    def damage(self) -> np.ndarray:
        """Damage D in [0, 1] per particle (paper Eq. 43), (n,)."""
        self.obs.damage()
        return layout.get(self.damage_f)

    def positions(self) -> np.ndarray:
        return self.spec.x + self.u.to_numpy()

    def displacements(self) -> np.ndarray:
        return self.u.to_numpy()

    def velocities(self) -> np.ndarray:
        return self.v.to_numpy()

    def strain_energy_density(self) -> np.ndarray:
        """Strain-energy density of the current displacement [J/m^3], (n,)."""
        self._current_strain_energy()
        return layout.get(self.W)

    def bond_state(self) -> np.ndarray:
        return self.state.to_numpy()[: self.n_bonds].astype(bool)

    def set_displacement(self, u: np.ndarray):
        self._sums_current = False
        self.u.from_numpy(np.ascontiguousarray(u, dtype=self.u.to_numpy().dtype))

    def set_velocity(self, v: np.ndarray):
        self.v.from_numpy(np.ascontiguousarray(v, dtype=self.v.to_numpy().dtype))

    # ------------------------------------------------------------------ checkpoints
    # the solver's mutable fields, then the ADR state's (their names in a checkpoint)
    # (the model's own, ``m.state_fields``, after the ADR's: the O(N) model's "A" and "Sp")
    _STATE_FIELDS = ("u", "v", "acc", "state", "W", "work", "diss", "bext", "damage_f")
    _ADR_FIELDS = ("lam", "fcur", "fold")

    def _state_fields(self) -> dict:
        """Checkpoint name -> field, for everything a step reads besides the reference data."""
        d = {k: getattr(self, k) for k in self._STATE_FIELDS}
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
