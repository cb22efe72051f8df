"""The Taichi solver: fields, kernels and the time step.

Reference data (positions, volumes, CSR families, weights) are allocated once
from a :class:`~cbpd_taichi.model.Specimen`; the changing state is the
displacement, velocity, acceleration, bond status and the per-particle sums of
the bond-pair term. ``ti.init`` must have been called (see
:func:`cbpd_taichi.init`); the precision of every real field is Taichi's
``default_fp``.

Energy of the discrete model (physics notes sec. 1 and 3), per particle i::

    W_i = 1/4 sum_j c_n |xi_ij| s_ij^2 w_ij + 1/2 k_t (S0_i S2_i - S1_i^2)
    Sn_i = sum_j w_ij dphi_ij^n,   w_ij = beta_ij V_j  (intact bonds)

with ``dphi_ij = atan2(xi x y, xi . y)`` the signed rotation of bond ij. The
forces are its exact gradient (O(N) form)::

    f_p = sum_j w_pj [c_n s_pj e_pj + k_t (g_pj + g_jp) e_perp_pj / |y_pj|]
    g_pj = S0_p dphi_pj - S1_p

Where the material's bond-pair stiffness is negative (``Material.pair == "stretch"``)
the pair term measures the bonds' stretches instead of their rotations::

    Sn_i = sum_j w_ij g_ij s_ij^n,   g_ij = |xi_ij| / delta
    f_p = sum_j w_pj [c_n s_pj + (k_t / delta) (g_pj + g_jp)] e_pj,   g_pj = S0_p s_pj - S1_p

which is W_i = sum_j w_ij |xi_ij| (c_n/4 + k_t S0_i/(2 delta)) s_ij^2 + |k_t|/2 S1_i^2 >= 0
on every family, intact or damaged (README, "The model as implemented").
"""

import math

import numpy as np
import taichi as ti

from .model import TIME_FUNCTIONS, Specimen

PI = math.pi
# atan of Cephes (S. L. Moshier, atan.c): |t| reduced to [0, 0.66] by t -> (t - 1)/(t + 1)
# or -1/t, then a (4, 5) rational function; peak relative error 2.2e-16 in double
_ATP = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
_ATQ = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)
_T3P8 = 2.41421356237309504880  # tan(3 pi / 8)
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - PIO2 in double


@ti.func
def _angle(cr, dt):
    """atan2(cr, dt) in (-pi, pi] without branches or library calls, so that the bond
    loops vectorise (two divisions, nine multiply-adds). (0, 0) gives 0."""
    ax = ti.abs(dt)
    ay = ti.abs(cr)
    big = ay > _T3P8 * ax
    mid = (ay > 0.66 * ax) & (big == 0)
    num = ti.select(big, -ax, ti.select(mid, ay - ax, ay))
    den = ti.select(big, ay, ti.select(mid, ay + ax, ax))
    x = num / ti.select(den == 0, 1.0, den)
    z = x * x
    p = (((_ATP[0] * z + _ATP[1]) * z + _ATP[2]) * z + _ATP[3]) * z + _ATP[4]
    q = ((((z + _ATQ[0]) * z + _ATQ[1]) * z + _ATQ[2]) * z + _ATQ[3]) * z + _ATQ[4]
    r = ti.select(big, 0.5 * PI, ti.select(mid, 0.25 * PI, 0.0)) + (
        (x * (z * p / q) + x) + ti.select(big, _MOREBITS, ti.select(mid, 0.5 * _MOREBITS, 0.0))
    )
    r = ti.select(dt < 0, PI - r, r)
    return ti.select(cr < 0, -r, r)


_A3, _A5, _A7, _A9, _A11, _A13, _A15 = (1.0 / 3, 1.0 / 5, 1.0 / 7, 1.0 / 9, 1.0 / 11, 1.0 / 13, 1.0 / 15)


@ti.func
def _angle_small(cr, dt):
    """(atan2(cr, dt), ok): the series of atan t, t = cr / dt, to t^15, exact to rounding
    (truncation below t^17 / 17 < 1e-18) where ok: dt > 0 and |t| < 0.1, which holds for
    the bonds of a particle that has not rotated more than about 5 degrees. One
    division and eight multiply-adds, against two and nine for ``_angle``."""
    t = cr / dt
    z = t * t
    a = t * (((((((-_A15 * z + _A13) * z - _A11) * z + _A9) * z - _A7) * z + _A5) * z - _A3) * z + 1.0)
    return a, (dt > 0) & (ti.abs(cr) < 0.1 * dt)


@ti.func
def _wrap(a):
    """Angle wrapped to (-pi, pi]."""
    return a - 2.0 * PI * ti.round(a / (2.0 * PI))


@ti.func
def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


@ti.func
def _wrap1(a):
    """Wrap an angle known to lie in (-3 pi, 3 pi) to (-pi, pi] without rounding (selects,
    no branches)."""
    return a - ti.select(a > PI, 2.0 * PI, 0.0) + ti.select(a <= -PI, 2.0 * PI, 0.0)


_BYTES = {ti.u8: 1, ti.i32: 4, ti.f32: 4, ti.f64: 8}


def _aligned(n: int, dtype) -> int:
    """Elements to allocate for a scalar field of n elements of ``dtype`` so that its byte size
    is a multiple of 8. Taichi 1.7's SPIR-V back ends (Vulkan, Metal, OpenGL) lay the fields
    of an SNode tree out sorted by byte size and packed without alignment padding, and address
    an element of s bytes at s * floor(offset / s): a field after one of a byte size that is
    not a multiple of 8 starts early and overlaps it (tools/repro_vulkan_f64.py). With every
    field a multiple of 8 bytes every offset is aligned. The CPU back end aligns each field
    itself; there this only adds a few unused elements."""
    k = 8 // _BYTES[dtype]
    return -(-n // k) * k


def _spirv_arch() -> bool:
    return str(ti.lang.impl.current_cfg().arch).split(".")[-1] in ("vulkan", "metal", "opengl", "gles")


def backend_problem(model: str) -> str | None:
    """Why ``model`` cannot run on the started Taichi back end and precision (None: it can)."""
    if model == "algorithm1" and _spirv_arch() and ti.lang.impl.get_runtime().default_fp == ti.f64:
        return (
            "the Algorithm-1 reference kernel needs acos in f64, which Taichi's SPIR-V back ends (Vulkan, "
            "Metal, OpenGL) do not have. Fix: --precision f32 on this back end, or --arch cuda (or cpu) for f64."
        )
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
    * ``A`` (n,) vec4 (S0 [m^3], S1 [m^3 rad], S2 [m^3 rad^2], psi [rad]): the bond-pair
      sums of the current step and each particle's reference rotation; ``Sp`` the previous
      step's, in the current psi frame
    * ``u2`` (n,) the second displacement buffer of the fused step [m]; ``fs`` (n,) the
      stretch force density of the first pass [N/m^3]
    * ``W`` (n,) strain-energy density [J/m^3]; ``work`` (n,) external work [J];
      ``diss`` (n,) energy dissipated by broken bonds [J]
    """

    def __init__(self, spec: Specimen, dt: float, *, model: str | None = None):
        self.spec = spec
        mat = spec.material
        self.model = model or mat.model  # "cbpd" | "bond_based" (k_t ignored) | "algorithm1"
        if self.model not in ("cbpd", "bond_based", "algorithm1"):
            raise ValueError(f"unknown kernel model {self.model!r}")
        self.real = ti.lang.impl.get_runtime().default_fp
        # SPIR-V back ends lack f64 transcendental functions
        self._spirv = _spirv_arch()
        problem = backend_problem(self.model)
        if problem:
            raise ValueError(problem)
        self.dt = float(dt)
        self.t = 0.0
        self.n_steps = 0
        n, nb = spec.n, spec.family.n_bonds
        self.n, self.n_bonds = n, nb
        self.c_n = float(mat.c_n)
        self.k_t = 0.0 if self.model == "bond_based" else float(mat.k_t)
        # the bond-pair term on the bonds' stretches (k_t < 0) instead of their rotations
        self.stretch_pair = self.model == "cbpd" and getattr(mat, "pair", "rotation") == "stretch"
        if self.model == "algorithm1" and getattr(mat, "pair", "rotation") == "stretch":
            raise ValueError(
                "the Algorithm-1 reference kernel has the rotation form of the bond-pair term only; "
                "this material uses the stretch form (k_t < 0). Fix: material.pair_term: rotation."
            )
        self.inv_delta = 1.0 / float(mat.delta)
        # share of a bond's pair terms k_t/2 (Q_i + Q_j) in its failure energy: all of them
        # (what its removal releases, so a crack dissipates G_c per area) or half (paper Eq. 39)
        self.pair_fail = 0.25 if getattr(mat, "bond_energy", "released") == "eq39" else 0.5
        self.w_c = float(mat.w_c)
        self.tension_only = bool(getattr(mat, "tension_only", False))
        self.rho = float(mat.rho)
        r = self.real
        vec = ti.types.vector(2, r)
        self.X = ti.Vector.field(2, r, n)
        self.u = ti.Vector.field(2, r, n)
        self.v = ti.Vector.field(2, r, n)
        self.acc = ti.Vector.field(2, r, n)
        # scalar fields: allocated with a multiple of 8 bytes (``_aligned``; the extra
        # elements are never read); ``_put`` and ``_len`` keep their NumPy views at n (n_bonds)
        nbb = max(nb, 1)
        self.vol = self._scalar(r, n)
        self.row_ptr = self._scalar(ti.i32, n + 1)
        self.col = self._scalar(ti.i32, nbb)
        # neighbour volumes in f32 (the step is memory bound; the same values serve
        # energy, forces and calibration checks, so they stay consistent)
        self.wgt = self._scalar(ti.f32, nbb)
        # reference bond vectors xi = X_j - X_i [m] (a contiguous load instead of a
        # gather of X_j in the bond loops) and their inverse lengths 1 / |xi| [1/m]
        self.xi = ti.Vector.field(2, r, max(nb, 1))
        self.ilen = self._scalar(r, nbb)
        self.rev = self._scalar(ti.i32, nbb)
        # bond state: 0 broken, 1 intact, 3 intact and unbreakable (an end in a no-fail
        # zone), 2 broken during the current kernel (its energy not yet booked)
        self.state = self._scalar(ti.u8, nbb)
        # packed per-particle angle state, one gather per neighbour:
        # A = (S0, S1, S2, psi) of this step; Sp = (S0, S1, S2) of the previous step in
        # the current psi frame, and psi
        self.A = ti.Vector.field(4, r, n)
        self.Sp = ti.Vector.field(4, r, n)
        self.W = self._scalar(r, n)
        # within a step (O(N) model): the stretch force density of the first bond pass
        # [N/m^3], read by the second
        self.fs = ti.Vector.field(2, r, n if self.model == "cbpd" else 1)
        # the other displacement buffer [m]: the force kernel of a step reads the
        # neighbours' displacements from one buffer and drifts them into the other
        self.u2 = ti.Vector.field(2, r, n if self.model != "algorithm1" else 1)
        self.work = ti.field(ti.f64, n)
        self.diss = ti.field(ti.f64, n)
        self.damage_f = self._scalar(r, n)
        # boundary conditions (see Specimen)
        self.vgroup = self._scalar(ti.i32, n)
        self.vmask = ti.Vector.field(2, r, n)
        self.vamp = ti.Vector.field(2, r, n)
        self.bgroup = self._scalar(ti.i32, n)
        self.bamp = ti.Vector.field(2, r, n)
        self.brad = self._scalar(r, n)
        self.bext = ti.Vector.field(2, r, n)
        ng = max(len(spec.groups), 1)
        self.gtype = self._scalar(ti.i32, ng)
        self.gpar = ti.Vector.field(4, r, ng)  # t1, tau, centre x, centre y
        self.lam = self._scalar(r, n)  # ADR fictitious density per unit volume / dt^2
        self.fcur = ti.Vector.field(2, r, n)
        self.fold = ti.Vector.field(2, r, n)
        self.adr_nd = ti.Vector.field(2, ti.f64, n)
        if self.model == "algorithm1":
            self.g_alg = self._scalar(r, nbb)
            self.q_alg = self._scalar(r, nbb)
        self._vec = vec
        self._upload()

    # ------------------------------------------------------------------ setup
    def _scalar(self, dtype, n: int):
        """A scalar field of n elements, allocated with ``_aligned(n, dtype)``."""
        f = ti.field(dtype, _aligned(n, dtype))
        self._len = getattr(self, "_len", {})
        self._len[id(f)] = n
        return f

    def _put(self, fld, a: np.ndarray):
        """``fld.from_numpy(a)`` for a field that may have more elements than ``a`` (``_scalar``)."""
        m = fld.shape[0]
        if a.shape[0] < m:
            a = np.concatenate([a, np.zeros((m - a.shape[0], *a.shape[1:]), a.dtype)])
        fld.from_numpy(np.ascontiguousarray(a))

    def _get(self, fld) -> np.ndarray:
        """``fld.to_numpy()`` cut to the field's n (``_scalar``)."""
        return fld.to_numpy()[: self._len.get(id(fld), fld.shape[0])]

    def _upload(self):
        s, f = self.spec, self.spec.family
        rt = np.float64 if self.real == ti.f64 else np.float32
        self.X.from_numpy(s.x.astype(rt))
        self._put(self.vol, s.vol.astype(rt))
        self._put(self.row_ptr, f.row_ptr.astype(np.int32))
        if self.n_bonds:
            self._put(self.col, f.col.astype(np.int32))
            self._put(self.wgt, (f.beta * s.vol[f.col]).astype(np.float32))
            xi = s.x[f.col] - s.x[f.rows()]
            self.xi.from_numpy(xi.astype(rt))
            self._put(self.ilen, (1.0 / np.sqrt(np.einsum("ij,ij->i", xi, xi))).astype(rt))

            self._put(self.rev, f.rev.astype(np.int32))
            self._put(self.state, self._initial_state())
        self._put(self.vgroup, s.vgroup.astype(np.int32))
        self.vmask.from_numpy(s.vmask.astype(rt))
        self.vamp.from_numpy(s.vamp.astype(rt))
        self._put(self.bgroup, s.bgroup.astype(np.int32))
        self.bamp.from_numpy(s.bamp.astype(rt))
        self._put(self.brad, s.brad.astype(rt))
        if s.groups:
            self._put(self.gtype, np.array([TIME_FUNCTIONS[g["type"]] for g in s.groups], np.int32))
            self.gpar.from_numpy(np.array([[g["t1"], g["tau"], *g["center"]] for g in s.groups], rt))
        self.reset_state()

    def _initial_state(self) -> np.ndarray:
        s, f = self.spec, self.spec.family
        unbreakable = s.nofail[f.rows()] | s.nofail[f.col]
        return np.where(s.cut, 0, np.where(unbreakable, 3, 1)).astype(np.uint8)

    def reset_state(self):
        """Zero displacement, velocity and accumulators; restore the initial bonds."""
        for fld in (self.u, self.v, self.acc, self.bext):
            fld.fill(0)
        for fld in (self.A, self.Sp, self.work, self.diss, self.W):
            fld.fill(0)

        if self.n_bonds:
            self._put(self.state, self._initial_state())
        self.t = 0.0
        self.n_steps = 0
        self._initial_forces()

    def _initial_forces(self):
        self.geometry_pass(fail=False)
        self._forces_only()

    # ------------------------------------------------------------------ helpers
    @ti.func
    def _stretch(self, xi, eta, y, il):
        """Bond stretch s = |y| / L - 1 of y = xi + eta [-] and s / |y| [1/m], with
        il = 1 / L = 1 / |xi|, as s = (2 xi.eta + eta.eta) / ((|y| + L) L): no
        cancellation of |y| - L (|y| ~ 1e-3 m, |y| - L ~ 1e-7 m, which f32 cannot
        resolve), exactly 0 at eta = 0 in either precision, bitwise the same from both
        ends of the bond, and a single division for both numbers."""
        ly = y.norm()
        sl = (2.0 * xi.dot(eta) + eta.dot(eta)) * il * il / ((ly * il + 1.0) * ly)
        return sl * ly, sl

    @ti.func
    def _bond(self, b, ufield: ti.template(), ui):
        """Bond b of a particle with displacement ui: (j, xi, eta, y) with the reference
        vector xi [m], the relative displacement eta = u_j - u_i [m] (what f32 computes
        from, see ``_stretch``) and the deformed vector y = xi + eta [m]."""
        j = self.col[b]
        xi = self.xi[b]
        eta = ufield[j] - ui
        return j, xi, eta, xi + eta

    @ti.func
    def _bond_cross(self, xi, eta, y):
        """xi x y (= xi x eta), in f32 from eta (see ``_stretch``)."""
        c = ti.cast(0.0, self.real)
        if ti.static(self.real == ti.f64):
            c = _cross(xi, y)
        else:
            c = _cross(xi, eta)
        return c

    @ti.func
    def _pair_var(self, xi, eta, y, s, small: ti.template()):
        """(x, ok): the bond's pair variable, its rotation dphi [rad] (rotation form; with
        ``small`` the series, ok where it applies) or its stretch s [-] (stretch form)."""
        x = s * 0.0
        ok = 1
        if ti.static(self.stretch_pair):
            x = s
        else:
            cr = self._bond_cross(xi, eta, y)
            dd = xi.dot(y)
            if ti.static(small):
                x, ok = _angle_small(cr, dd)
            else:
                x = _angle(cr, dd)
        return x, ok

    @ti.func
    def _rel(self, x, psi):
        """The pair variable x relative to a particle's reference value psi: wrapped to
        (-pi, pi] for rotations, a plain difference for stretches."""
        d = x - psi
        if ti.static(not self.stretch_pair):
            d = _wrap1(d)
        return d

    @ti.func
    def _pair_w(self, w, il):
        """Weight of a bond in the pair sums [m^3]: w (rotation form), w |xi| / delta (stretch)."""
        q = w
        if ti.static(self.stretch_pair):
            q = w * self.inv_delta / il
        return q

    @ti.func
    def _fac(self, g, t):
        """Time function of load group g at time t [s] (1 constant, ramp, exp, linear).
        exp is taken in the real precision, and in f32 where the back end has no f64
        exp (SPIR-V: Vulkan, Metal), where f64 runs keep 7 digits of this factor."""
        ty = self.gtype[g]
        p = self.gpar[g]
        f = ti.cast(1.0, self.real)
        if ty == 1:
            f = ti.min(t / p[0], 1.0)
        elif ty == 2:
            a = ti.cast(-t / p[1], self.real)
            if ti.static(self._spirv and self.real == ti.f64):
                f = ti.cast(ti.exp(ti.cast(a, ti.f32)), self.real)
            else:
                f = ti.exp(a)
        elif ty == 3:
            f = t / p[0]
        return f

    @ti.func
    def _body_force(self, i, t, ufield: ti.template()):
        b = ti.Vector([0.0, 0.0], self.real)
        g = self.bgroup[i]
        if g >= 0:
            f = self._fac(g, t)
            b = self.bamp[i] * f
            if self.brad[i] != 0:
                c = ti.Vector([self.gpar[g][2], self.gpar[g][3]], self.real)
                d = self.X[i] + ufield[i] - c
                b += self.brad[i] * f * d / ti.max(d.norm(), 1e-30)
        return b

    # ------------------------------------------------------------------ kernels
    @ti.kernel
    def _kick_drift(self, dt: ti.f64, t_half: ti.f64):
        """Half kick v += dt/2 a, prescribed velocities at t + dt/2, drift u += dt v;
        the reference rotation psi moves to the mean bond rotation (physics notes sec. 3)."""
        for i in range(self.n):
            self._kd(i, self.v[i], self.acc[i], dt, t_half, self.u, self.u)

    @ti.func
    def _kd(self, i, v0, a0, dt, t_half, src: ti.template(), dst: ti.template()):
        """The first half of a velocity-Verlet step for particle i from v0, a0, drifting
        src[i] into dst[i] (see ``_kick_drift``; also fused into the end of the previous
        step)."""
        vi = v0 + 0.5 * dt * a0
        g = self.vgroup[i]
        if g >= 0:
            m = self.vmask[i]
            vset = self.vamp[i] * self._fac(g, t_half)
            vnew = (1 - m) * vi + m * vset
            # work done by the constraint in this half step, booked so that the constrained
            # components' kinetic energy closes exactly with the trapezoidal work of the other
            # forces on them: 1/2 m (v_half^2 - v_n^2) - m dt/2 a_n . v_half (also for a
            # velocity that jumps, as an impact at t = 0; the impulse times v_half would
            # book 1/2 m |v_half - v_n|^2 more per half step)
            self.work[i] += self.rho * self.vol[i] * (m * (0.5 * (vnew * vnew - v0 * v0) - 0.5 * dt * a0 * vnew)).sum()
            vi = vnew
        self.v[i] = vi
        dst[i] = src[i] + dt * vi
        if ti.static(self.model == "cbpd"):
            sp = self.Sp[i]
            if sp[0] > 0:
                dpsi = sp[1] / sp[0]
                psi = sp[3] + dpsi
                if ti.static(not self.stretch_pair):
                    psi = _wrap(psi)
                # the previous sums, seen from the new reference rotation; there S1 is 0
                # (the mean rotation), stored as exactly 0, which ``_bond_fail`` relies on
                self.Sp[i] = ti.Vector([sp[0], 0.0, sp[2] - 2 * dpsi * sp[1] + dpsi * dpsi * sp[0], psi])

    @ti.func
    def _bond_fail(self, s, il, d, d_j, sp_i, sp_j):
        """Energy-based failure test of an intact breakable bond (Eqs. 39-42), its
        bond-pair part from the previous step's sums: w_bond / L > w_c / L, the same
        comparison without a division. It reads only numbers that are bitwise the same
        from both ends of the bond, so both ends take the same decision. The previous
        sums are in each end's current psi frame, where S1 = 0 (``_kd``); so
        Q = S2 - 2 d S1 + d^2 S0 = S2 + d^2 S0, one gather fewer."""
        q = (sp_i[2] + d * d * sp_i[0]) + (sp_j[2] + d_j * d_j * sp_j[0])
        # the bond's pair energy, pair_fail k_t (Q_i + Q_j) times its pair weight g (1, or
        # |xi|/delta in the stretch form), divided by L: with pair_fail = 1/2 the energy its
        # removal releases (removing bond j from i's sums lowers S0 S2 - S1^2 by q_j Q_i exactly)
        qs = il
        if ti.static(self.stretch_pair):
            qs = ti.cast(self.inv_delta, self.real)
        crit = 0.5 * self.c_n * s * s + self.pair_fail * self.k_t * q * qs > self.w_c * il
        if ti.static(self.tension_only):
            crit = crit & (s > 0)
        return crit

    @ti.func
    def _bb_fail(self, s, il):
        """Bond-based failure: 0.5 c_n s^2 L > w_c, without the division."""
        crit = 0.5 * self.c_n * s * s > self.w_c * il
        if ti.static(self.tension_only):
            crit = crit & (s > 0)
        return crit

    @ti.kernel
    def _sums(self, fail: ti.template(), dt: ti.f64, src: ti.template()):
        """First bond pass of the O(N) model: bond rotations dphi, the sums S0, S1, S2
        (physics notes sec. 3) and the stretch part of the force; with ``fail``, first
        the energy-based failure of each bond (``_bond_fail``), so that the forces of
        this step already lack the broken bonds.

        The bond loop is a branch-free reduction with no stores, which the compiler
        vectorises. A particle with a bond that breaks is redone by the scalar
        ``_sums_rare``, which also books the dissipated energy."""
        for i in range(self.n):
            s0, s1, s2, fs, n_rare, n_big = self._sums_loop(i, fail, src, True)
            small = 1
            if n_big > 0:  # a bond rotated beyond the series: the loop with the full atan2
                small = 0
                s0, s1, s2, fs, n_rare, n_big = self._sums_loop(i, fail, src, False)
            if n_rare > 0:
                s0, s1, s2, fs = self._sums_rare(i, fail, dt, src, small)
            self.A[i] = ti.Vector([s0, s1, s2, self.Sp[i][3]])
            self.fs[i] = self.c_n * fs

    @ti.func
    def _sums_loop(self, i, fail: ti.template(), src: ti.template(), small: ti.template()):
        """The vectorised bond loop of ``_sums`` for particle i: (S0, S1, S2, stretch
        force / c_n, bonds that break, bonds the series cannot take (``small``))."""
        s0 = ti.cast(0.0, self.real)
        s1 = ti.cast(0.0, self.real)
        s2 = ti.cast(0.0, self.real)
        fs = ti.Vector([0.0, 0.0], self.real)
        n_rare = 0
        n_big = 0
        ui = src[i]
        sp_i = self.Sp[i]
        psi_i = sp_i[3]
        for b in range(self.row_ptr[i], self.row_ptr[i + 1]):
            st = self.state[b]
            j, xi, eta, y = self._bond(b, src, ui)
            il = self.ilen[b]
            s, sl = self._stretch(xi, eta, y, il)
            # the bond's rotation (or stretch): bitwise the same seen from either end
            # (cross and dot products are unchanged when both vectors flip); then
            # relative to each end's psi
            keep = st != 0
            r, ok = self._pair_var(xi, eta, y, s, small)
            if ti.static(small and not self.stretch_pair):
                n_big += ti.cast(keep & (ok == 0), ti.i32)
            d = self._rel(r, psi_i)
            if ti.static(fail):
                sp_j = self.Sp[j]
                brk = keep & (st == 1) & self._bond_fail(s, il, d, self._rel(r, sp_j[3]), sp_i, sp_j)
                keep = keep & (brk == 0)
                n_rare += ti.cast(brk, ti.i32)
            w = ti.cast(self.wgt[b], self.real)
            q = self._pair_w(w, il)
            s0 += ti.select(keep, q, 0.0)
            s1 += ti.select(keep, q * d, 0.0)
            s2 += ti.select(keep, q * d * d, 0.0)
            fs += ti.select(keep, w * sl, 0.0) * y
        return s0, s1, s2, fs, n_rare, n_big

    @ti.func
    def _sums_rare(self, i, fail: ti.template(), dt, src: ti.template(), small):
        """``_sums`` of particle i in scalar code, with the failure of bonds, whose energy
        is booked as dissipated. The same numbers as ``_sums``, so the same decisions.

        What a breaking bond takes out of the mechanical energy: e(u_n) + 1/2 grad e(u_n) .
        (u_{n+1} - u_n), its energy at the start of the step plus the work its force did in
        the first half kick (velocity Verlet's second half kick no longer has it). For the
        quadratic forms of the model that is the mean of the energies at the start and end of
        the step minus half the energy of the difference, e.g. for the stretch part
        1/2 (e(s_n) + e(s_{n+1})) - 1/2 e(s_{n+1} - s_n) = c_n/4 |xi| w s_n s_{n+1}. (The mean
        alone books 1/4 of the difference's energy too much per bond: 0.3 % of the edge
        impact's energy; a bond that breaks in the first step of an impulsive load held
        nothing and is booked 0.)"""
        s0 = ti.cast(0.0, self.real)
        s1 = ti.cast(0.0, self.real)
        s2 = ti.cast(0.0, self.real)
        fs = ti.Vector([0.0, 0.0], self.real)
        a0 = ti.cast(0.0, self.real)
        a1 = ti.cast(0.0, self.real)
        a2 = ti.cast(0.0, self.real)
        o1 = ti.cast(0.0, self.real)
        o2 = ti.cast(0.0, self.real)
        # sums of the pair variables' changes over the step, Delta = d - d_old: intact bonds
        # (h1, h2) and breaking bonds (b1, b2)
        h1 = ti.cast(0.0, self.real)
        h2 = ti.cast(0.0, self.real)
        b1 = ti.cast(0.0, self.real)
        b2 = ti.cast(0.0, self.real)
        e_diss = ti.cast(0.0, self.real)
        ui = src[i]
        sp_i = self.Sp[i]
        psi_i = sp_i[3]
        for b in range(self.row_ptr[i], self.row_ptr[i + 1]):
            st = self.state[b]
            if st != 0:
                j, xi, eta, y = self._bond(b, src, ui)
                il = self.ilen[b]
                s, sl = self._stretch(xi, eta, y, il)
                r, ok_ = self._pair_var(xi, eta, y, s, False)
                if ti.static(not self.stretch_pair):
                    if small:  # the rotation of the vector loop, bit for bit
                        r, ok_ = self._pair_var(xi, eta, y, s, True)
                d = self._rel(r, psi_i)
                w = ti.cast(self.wgt[b], self.real)
                q = self._pair_w(w, il)
                broke = False
                if ti.static(fail):
                    if st == 1:
                        sp_j = self.Sp[j]
                        broke = self._bond_fail(s, il, d, self._rel(r, sp_j[3]), sp_i, sp_j)
                # the bond at the start of the step: u_old = u - dt v_half
                dtr = ti.cast(dt, self.real)
                etao = eta - dtr * (self.v[j] - self.v[i])
                yo = y - dtr * (self.v[j] - self.v[i])
                so, slo = self._stretch(xi, etao, yo, il)
                ro, ok_ = self._pair_var(xi, etao, yo, so, False)
                do = self._rel(ro, psi_i)
                dd = self._rel(d, do)
                if broke:
                    self.state[b] = ti.u8(0)
                    e_diss += 0.25 * self.c_n * s * so * w / il
                    a0 += q
                    a1 += q * d
                    a2 += q * d * d
                    o1 += q * do
                    o2 += q * do * do
                    b1 += q * dd
                    b2 += q * dd * dd
                else:
                    s0 += q
                    s1 += q * d
                    s2 += q * d * d
                    fs += (w * sl) * y
                    h1 += q * dd
                    h2 += q * dd * dd
        if a0 > 0:
            full = (s0 + a0) * (s2 + a2) - (s1 + a1) * (s1 + a1)
            new = s0 * s2 - s1 * s1
            # the sums at the start of the step, with and without the broken bonds
            full_o = sp_i[0] * sp_i[2] - sp_i[1] * sp_i[1]
            new_o = (sp_i[0] - a0) * (sp_i[2] - o2) - (sp_i[1] - o1) * (sp_i[1] - o1)
            # the same quadratic forms of the changes Delta (see above)
            full_d = (s0 + a0) * (h2 + b2) - (h1 + b1) * (h1 + b1)
            new_d = s0 * h2 - h1 * h1
            e_diss += 0.25 * self.k_t * ((full - new) + (full_o - new_o) - (full_d - new_d))
            self.diss[i] += self.vol[i] * e_diss
        return s0, s1, s2, fs

    @ti.kernel
    def _alg1_pairs(self):
        """Reference: the paper's Algorithm 1, a double loop over bond pairs with an
        arccos per pair (O(family^2)). As printed it sums *unsigned* angle changes
        theta_jik - theta0_jik, which is not the gradient of its own energy; here
        each pair's term gets its sign from the geometry (the sign of the deformed
        cross product y_ij x y_ik), which makes it equal to dphi_ik - dphi_ij.
        Stores g_b = sum_k w_ik (dphi_ij - dphi_ik) and q_b = sum_k w_ik (dtheta)^2."""
        for i in range(self.n):
            xi_i = self.X[i]
            ui = self.u[i]
            for b in range(self.row_ptr[i], self.row_ptr[i + 1]):
                g = ti.cast(0.0, self.real)
                q = ti.cast(0.0, self.real)
                if self.state[b]:
                    j = self.col[b]
                    xj = self.X[j] - xi_i
                    yj = xj + self.u[j] - ui
                    for c in range(self.row_ptr[i], self.row_ptr[i + 1]):
                        if c != b and self.state[c]:
                            k = self.col[c]
                            xk = self.X[k] - xi_i
                            yk = xk + self.u[k] - ui
                            c0 = ti.math.clamp(xj.dot(xk) / (xj.norm() * xk.norm()), -1.0, 1.0)
                            c1 = ti.math.clamp(yj.dot(yk) / (yj.norm() * yk.norm()), -1.0, 1.0)
                            dth = ti.acos(c1) - ti.acos(c0)
                            sgn = ti.math.sign(_cross(yj, yk))
                            g -= ti.cast(self.wgt[c], self.real) * sgn * dth
                            q += ti.cast(self.wgt[c], self.real) * dth * dth
                self.g_alg[b] = g
                self.q_alg[b] = q

    @ti.func
    def _bond_terms(self, p, b, j, xi, eta, y):
        """(g_pj, g_jp, Q_p, Q_j) of bond b = p->j from the O(N) sums or Algorithm 1
        (stretch form: Q times the bond's pair weight |xi|/delta, so that k_t/2 (Q_p + Q_j)
        is the pair energy its removal releases in either form)."""
        g_pj = ti.cast(0.0, self.real)
        g_jp = ti.cast(0.0, self.real)
        q_p = ti.cast(0.0, self.real)
        q_j = ti.cast(0.0, self.real)
        if ti.static(self.model == "algorithm1"):
            rb = self.rev[b]
            g_pj, g_jp = self.g_alg[b], self.g_alg[rb]
            q_p, q_j = self.q_alg[b], self.q_alg[rb]
        elif ti.static(self.model == "cbpd"):
            ap, aj = self.A[p], self.A[j]
            il = self.ilen[b]
            s, sl = self._stretch(xi, eta, y, il)
            r, ok = self._pair_var(xi, eta, y, s, False)
            d_p = self._rel(r, ap[3])
            d_j = self._rel(r, aj[3])  # the same rotation in j's frame
            g_pj = ap[0] * d_p - ap[1]
            g_jp = aj[0] * d_j - aj[1]
            q_p = ap[2] - 2 * d_p * ap[1] + d_p * d_p * ap[0]
            q_j = aj[2] - 2 * d_j * aj[1] + d_j * d_j * aj[0]
            if ti.static(self.stretch_pair):
                g = self._pair_w(1.0, il)
                q_p *= g
                q_j *= g
        return g_pj, g_jp, q_p, q_j

    @ti.func
    def _internal(self, p, fail: ti.template(), src: ti.template(), dt=0.0):
        """Force density on p [N/m^3] and the energy density its broken bonds dissipated
        [J/m^3]. O(N) model: the stretch part of ``_sums`` plus the bond-pair part, from
        the displacement ``src`` that ``_sums`` used. With ``fail``: bond-based PD breaks
        over-stretched bonds here, before their force is used; the Algorithm-1 reference
        breaks them for the next step. (The O(N) model breaks bonds in ``_sums``.) The
        bond loops of the O(N) and bond-based models are branch-free (vectorised)."""
        f = ti.Vector([0.0, 0.0], self.real)
        e_diss = ti.cast(0.0, self.real)
        kt = self.k_t
        cn = self.c_n
        if ti.static(self.model == "cbpd"):
            fr, n_big = self._pair_force(p, src, True)
            if ti.static(self.stretch_pair):
                f = self.fs[p] + (kt * self.inv_delta) * fr
            else:
                if n_big > 0:
                    fr, n_big = self._pair_force(p, src, False)
                f = self.fs[p] + kt * fr
        elif ti.static(self.model == "bond_based"):
            up = src[p]
            n_brk = 0
            for b in range(self.row_ptr[p], self.row_ptr[p + 1]):
                st = self.state[b]
                j, xi, eta, y = self._bond(b, src, up)
                il = self.ilen[b]
                s, sl = self._stretch(xi, eta, y, il)
                keep = st != 0
                if ti.static(fail):
                    brk = (st == 1) & self._bb_fail(s, il)
                    keep = keep & (brk == 0)
                    n_brk += ti.cast(brk, ti.i32)
                f += ti.select(keep, ti.cast(self.wgt[b], self.real) * sl, 0.0) * y
            if ti.static(fail):
                if n_brk > 0:  # rare: the particle again in scalar code, breaking bonds
                    f *= 0.0
                    for b in range(self.row_ptr[p], self.row_ptr[p + 1]):
                        st = self.state[b]
                        if st != 0:
                            j = self.col[b]
                            xi = self.xi[b]
                            eta = src[j] - up
                            il = self.ilen[b]
                            y = xi + eta
                            s, sl = self._stretch(xi, eta, y, il)
                            w = ti.cast(self.wgt[b], self.real)
                            if st == 1 and self._bb_fail(s, il):
                                self.state[b] = ti.u8(0)
                                # what it takes out of the mechanical energy (see ``_sums_rare``)
                                dv = ti.cast(dt, self.real) * (self.v[j] - self.v[p])
                                so, slo = self._stretch(xi, eta - dv, y - dv, il)
                                e_diss += 0.25 * cn * s * so * w / il
                            else:
                                f += (w * sl) * y
            f *= cn
        else:
            up = self.u[p]
            for b in range(self.row_ptr[p], self.row_ptr[p + 1]):
                if self.state[b]:
                    j, xi, eta, y = self._bond(b, self.u, up)
                    il = self.ilen[b]
                    s, sl = self._stretch(xi, eta, y, il)
                    w = ti.cast(self.wgt[b], self.real)
                    fb = (cn * sl) * y
                    g_pj, g_jp, q_p, q_j = self._bond_terms(p, b, j, xi, eta, y)
                    fb += kt * (g_pj + g_jp) / y.dot(y) * ti.Vector([-y[1], y[0]])
                    if ti.static(fail):
                        e_bond = 0.5 * cn * s * s / il + self.pair_fail * kt * (q_p + q_j)
                        if e_bond > self.w_c and self.state[b] == 1:
                            self.state[b] = ti.u8(0)
                    f += w * fb
        return f, e_diss

    @ti.func
    def _pair_force(self, p, src: ti.template(), small: ti.template()):
        """Bond-pair force density of p / k_t from the sums of ``_sums`` (a vectorised
        loop; the rotations recomputed with the same choice of atan as ``_sums`` made
        for p: a stored rotation would be a store in the loop, which stops its
        vectorisation), and how many bonds the series could not take."""
        f = ti.Vector([0.0, 0.0], self.real)
        n_big = 0
        ap = self.A[p]
        up = src[p]
        for b in range(self.row_ptr[p], self.row_ptr[p + 1]):
            st = self.state[b]
            j, xi, eta, y = self._bond(b, src, up)
            aj = self.A[j]
            if ti.static(self.stretch_pair):
                s, sl = self._stretch(xi, eta, y, self.ilen[b])
                d_p = s - ap[3]
                d_j = s - aj[3]  # the same stretch in j's frame
                g = (ap[0] * d_p - ap[1]) + (aj[0] * d_j - aj[1])  # g_pj + g_jp
                # (k_t / delta) (g_pj + g_jp) e, e = y / |y| (sl / s = 1 / |y| is not
                # defined at s = 0)
                c = ti.select(st != 0, ti.cast(self.wgt[b], self.real) * g / y.norm(), 0.0)
                f += c * y
            else:
                r, ok = self._pair_var(xi, eta, y, eta[0] * 0.0, small)
                if ti.static(small):
                    n_big += ti.cast((st != 0) & (ok == 0), ti.i32)
                d_p = _wrap1(r - ap[3])
                d_j = _wrap1(r - aj[3])  # the same rotation in j's frame
                g = (ap[0] * d_p - ap[1]) + (aj[0] * d_j - aj[1])  # g_pj + g_jp
                # k_t (g_pj + g_jp) e_perp / |y|, e_perp = (-y1, y0) / |y|
                c = ti.select(st != 0, ti.cast(self.wgt[b], self.real) * g / y.dot(y), 0.0)
                f += c * ti.Vector([-y[1], y[0]])
        return f, n_big

    @ti.func
    def _strain_density(self, p):
        """Strain-energy density of particle p in the current displacement [J/m^3]:
        the stretch part from the bonds (a vectorised loop), the bond-pair part from the
        sums of the last geometry pass, which ``strain_energy_density`` keeps current."""
        e = ti.cast(0.0, self.real)
        up = self.u[p]
        s2 = ti.cast(0.0, self.real)
        for b in range(self.row_ptr[p], self.row_ptr[p + 1]):
            xi = self.xi[b]
            eta = self.u[self.col[b]] - up
            il = self.ilen[b]
            s, _ = self._stretch(xi, eta, xi + eta, il)
            w = ti.cast(self.wgt[b], self.real)
            e += ti.select(self.state[b] != 0, 0.25 * self.c_n * s * s * w / il, 0.0)
            if ti.static(self.model == "algorithm1"):
                s2 += ti.select(self.state[b] != 0, w * self.q_alg[b], 0.0)
        if ti.static(self.model == "cbpd"):
            a = self.A[p]
            e += 0.5 * self.k_t * (a[0] * a[2] - a[1] * a[1])
        elif ti.static(self.model == "algorithm1"):
            e += 0.25 * self.k_t * s2
        return e

    @ti.kernel
    def _strain_energy(self):
        for p in range(self.n):
            self.W[p] = self._strain_density(p)

    @ti.kernel
    def _forces_only(self):
        """Accelerations of the current state, no failure (initial state, tests)."""
        for p in range(self.n):
            f, _ = self._internal(p, False, self.u)
            if ti.static(self.model == "cbpd"):
                self.Sp[p] = self.A[p]
            self.bext[p] = self._body_force(p, 0.0, self.u)
            self.acc[p] = (f + self.bext[p]) / self.rho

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
    ):
        """Internal forces of the displacement ``src``, bond failure, external loads at
        t + dt, second half kick; with ``drift``, at once the first half of the next
        step (``_kd`` at t_next = t + 3 dt / 2) into ``dst`` (another buffer: the
        neighbours' displacements are read from src)."""
        for p in range(self.n):
            f = ti.Vector([0.0, 0.0], self.real)
            e_diss = ti.cast(0.0, self.real)
            f, e_diss = self._internal(p, fail, src, dt)
            self.diss[p] += self.vol[p] * e_diss
            if ti.static(self.model == "cbpd"):
                self.Sp[p] = self.A[p]
            b_new = self._body_force(p, t_new, src)
            vh = self.v[p]
            # trapezoidal work of the external body force over the drift dt * v_half
            self.work[p] += 0.5 * dt * self.vol[p] * (self.bext[p] + b_new).dot(vh)
            self.bext[p] = b_new
            a = (f + b_new) / self.rho
            self.acc[p] = a
            vi = vh + 0.5 * dt * a
            g = self.vgroup[p]
            if g >= 0:
                m = self.vmask[p]
                vset = self.vamp[p] * self._fac(g, t_new) * m
                vnew = (1 - m) * vi + vset
                # the second half step's constraint work (see ``_kd``):
                # 1/2 m (v_{n+1}^2 - v_half^2) - m dt/2 a_{n+1} . v_half
                self.work[p] += self.rho * self.vol[p] * (m * (0.5 * (vnew * vnew - vh * vh) - 0.5 * dt * a * vh)).sum()
                vi = vnew
            self.v[p] = vi
            if ti.static(self.model != "algorithm1"):
                if drift:
                    self._kd(p, vi, a, dt, t_next, src, dst)

    @ti.kernel
    def _bond_ratio(self):
        """Largest bond energy / w_c over the intact breakable bonds of each particle."""
        for p in range(self.n):
            best = ti.cast(0.0, self.real)
            up = self.u[p]
            for b in range(self.row_ptr[p], self.row_ptr[p + 1]):
                j = self.col[b]
                if self.state[b] == 1:
                    xi = self.xi[b]
                    y = xi + self.u[j] - up
                    eta = self.u[j] - up  # f32: see _stretch
                    il = self.ilen[b]
                    s, _ = self._stretch(xi, eta, y, il)
                    e_bond = 0.5 * self.c_n * s * s / il
                    if ti.static(self.model != "bond_based"):
                        _, _, q_p, q_j = self._bond_terms(p, b, j, xi, eta, y)
                        e_bond += self.pair_fail * self.k_t * (q_p + q_j)
                    best = ti.max(best, e_bond / self.w_c)
            self.damage_f[p] = best

    def bond_energy_ratio(self) -> np.ndarray:
        """Per particle, the largest w_bond / w_c of its intact bonds (1 = about to break)."""
        self.geometry_pass()
        self._bond_ratio()
        return self._get(self.damage_f)

    @ti.kernel
    def _damage(self):
        """Eq. 43: D_i = 1 - (intact weighted family) / (whole weighted family)."""
        for i in range(self.n):
            tot = ti.cast(0.0, self.real)
            ok = ti.cast(0.0, self.real)
            for b in range(self.row_ptr[i], self.row_ptr[i + 1]):
                tot += ti.cast(self.wgt[b], self.real)
                ok += ti.cast(self.wgt[b], self.real) * ti.cast(self.state[b] != 0, self.real)
            self.damage_f[i] = 1.0 - ok / tot if tot > 0 else 1.0

    @ti.kernel
    def _energies(self) -> ti.types.vector(5, ti.f64):
        out = ti.Vector([0.0, 0.0, 0.0, 0.0, 0.0], ti.f64)
        for i in range(self.n):
            vi = ti.cast(self.v[i], ti.f64)
            out[0] += 0.5 * self.rho * self.vol[i] * vi.norm_sqr()
            out[1] += ti.cast(self.vol[i] * self.W[i], ti.f64)
            out[2] += self.work[i]
            out[3] += self.diss[i]
        for i in range(self.n):  # broken directed bonds, one reduction per particle
            nb = 0
            for b in range(self.row_ptr[i], self.row_ptr[i + 1]):
                nb += ti.cast(self.state[b] == 0, ti.i32)
            out[4] += ti.cast(nb, ti.f64)
        return out

    # ------------------------------------------------------------------ ADR
    @ti.kernel
    def _adr_lambda(self):
        """Fictitious density of adaptive dynamic relaxation (Kilic & Madenci 2010):
        lambda_i / dt^2 = sum_j w_ij (c_n/|xi| + 2|k_t| S0_i/|xi|^2), a bound on the
        row sum of the stiffness (cf. paper Eq. 47; the stretch form's pair term only
        lowers the stiffness, see ``Material.stable_dt``)."""
        for i in range(self.n):
            acc = ti.cast(0.0, self.real)
            for b in range(self.row_ptr[i], self.row_ptr[i + 1]):
                L = (self.X[self.col[b]] - self.X[i]).norm()
                w = ti.cast(self.wgt[b], self.real)
                if ti.static(self.stretch_pair):
                    acc += w * self.c_n / L
                else:
                    acc += w * (self.c_n / L + 2.0 * ti.abs(self.k_t) * self.A[i][0] / (L * L))
            self.lam[i] = acc

    @ti.kernel
    def _adr_force(self, t: ti.f64):
        for p in range(self.n):
            f, _ = self._internal(p, False, self.u)
            self.fcur[p] = f + self._body_force(p, t, self.u)

    @ti.kernel
    def _adr_damping(self, dt: ti.f64):
        """Per particle: numerator u.K.u (local diagonal stiffness from the force change)
        and u.u of the damping coefficient, summed on the host in a fixed order so that
        ADR runs are reproducible bit for bit on a multi-core CPU."""
        for i in range(self.n):
            free = ti.Vector([1.0, 1.0], self.real)
            if self.vgroup[i] >= 0:
                free = 1 - self.vmask[i]
            num = ti.cast(0.0, ti.f64)
            den = ti.cast(0.0, ti.f64)
            for c in ti.static(range(2)):
                vi = self.v[i][c]
                if free[c] > 0 and vi != 0:
                    k = -(self.fcur[i][c] - self.fold[i][c]) / (self.lam[i] * dt * vi)
                    num += ti.cast(self.u[i][c] * k * self.u[i][c], ti.f64)
                den += ti.cast(free[c] * self.u[i][c] * self.u[i][c], ti.f64)
            self.adr_nd[i] = ti.Vector([num, den])

    @ti.kernel
    def _adr_update(self, dt: ti.f64, c: ti.f64, first: ti.i32, t_half: ti.f64):
        for i in range(self.n):
            F = self.fcur[i]
            lam = self.lam[i]
            vi = ti.Vector([0.0, 0.0], self.real)
            if first:
                vi = 0.5 * F / lam
            else:
                vi = ((2.0 - c * dt) * self.v[i] + 2.0 * F / lam) / (2.0 + c * dt)
            g = self.vgroup[i]
            if g >= 0:
                m = self.vmask[i]
                vi = (1 - m) * vi + m * self.vamp[i] * self._fac(g, t_half)
            self.v[i] = vi
            self.u[i] += dt * vi
            self.fold[i] = F

    @ti.kernel
    def _residual(self) -> ti.types.vector(2, ti.f64):
        """(sum |F|^2 over free components, sum |F|^2 over constrained ones) [N^2/m^6]."""
        out = ti.Vector([0.0, 0.0], ti.f64)
        for i in range(self.n):
            free = ti.Vector([1.0, 1.0], self.real)
            if self.vgroup[i] >= 0:
                free = 1 - self.vmask[i]
            for c in ti.static(range(2)):
                f2 = ti.cast(self.fcur[i][c] * self.fcur[i][c], ti.f64)
                out[0] += free[c] * f2
                out[1] += (1 - free[c]) * f2
        return out

    def adr_step(self, n: int = 1):
        """``n`` steps of adaptive dynamic relaxation with fictitious step ``dt``
        (quasi-static equilibrium; the prescribed velocities act as displacement
        rates per unit fictitious time). No bond failure."""
        dt = self.dt
        if not getattr(self, "_adr_ready", False):
            self.geometry_pass()
            self._adr_lambda()
            self.v.fill(0)
            self._adr_ready = True
            self._adr_first = True
        for _ in range(n):
            self.geometry_pass()
            self._adr_force(self.t)
            c = 0.0
            if not self._adr_first:
                self._adr_damping(dt)
                num, den = (float(v) for v in self.adr_nd.to_numpy().sum(axis=0))
                c = 2.0 * math.sqrt(num / den) if den > 0 and num > 0 else 0.0
                c = min(c, 1.9 / dt)
            self._adr_update(dt, c, int(self._adr_first), self.t + 0.5 * dt)
            self._adr_first = False
            self.t += dt
            self.n_steps += 1
        self._sums_current = False  # the ADR update moved u after its force pass

    def residual(self) -> dict:
        """Force residual of the current state: norms over free and constrained DOFs."""
        self.geometry_pass()
        self._adr_force(self.t)
        r = self._residual()
        free, cons = math.sqrt(r[0]), math.sqrt(r[1])
        return {"free": free, "constrained": cons, "relative": free / cons if cons > 0 else float("nan")}

    # ------------------------------------------------------------------ public
    def geometry_pass(self, fail: bool = False):
        """Bond rotations and sums of the current state (first pass of a step)."""
        self._sums_current = True
        if self.model == "cbpd":
            self._sums(fail, self.dt, self.u)
        elif self.model == "algorithm1":
            self._alg1_pairs()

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
        reference keeps three.)"""
        dt = self.dt
        if self.model == "algorithm1":
            for _ in range(n):
                self._kick_drift(dt, self.t + 0.5 * dt)
                self._alg1_pairs()
                self._forces_kick(dt, self.t + dt, bool(fail), 0, 0.0, self.u, self.u)
                self.t += dt
                self.n_steps += 1
            self._sums_current = getattr(self, "_sums_current", False) or n > 0
            return
        if n < 1:
            return
        self._kick_drift(dt, self.t + 0.5 * dt)
        cur, nxt = self.u, self.u2
        for k in range(n):
            if self.model == "cbpd":
                self._sums(bool(fail), dt, cur)
            more = k < n - 1
            # t_next as _kick_drift would compute it after self.t += dt (bitwise the same
            # whether or not steps are split across calls)
            self._forces_kick(dt, self.t + dt, bool(fail), int(more), (self.t + dt) + 0.5 * dt, cur, nxt)
            self.t += dt
            self.n_steps += 1
            if more:
                cur, nxt = nxt, cur
        if cur is not self.u:
            self._copy(cur, self.u)
        self._sums_current = True

    def compute_forces(self) -> np.ndarray:
        """Force densities [N/m^3] of the current displacement (no failure), (n, 2)."""
        self.geometry_pass(fail=False)
        self._forces_only()
        return self.acc.to_numpy().astype(np.float64) * self.rho - self.bext.to_numpy()

    def _current_strain_energy(self):
        if not getattr(self, "_sums_current", False):
            self.geometry_pass()
        self._strain_energy()

    def energies(self) -> dict:
        """Kinetic, strain, external work, dissipated [J]; broken bonds (directed/2)."""
        self._current_strain_energy()
        e = self._energies()
        return {
            "kinetic": float(e[0]),
            "strain": float(e[1]),
            "external_work": float(e[2]),
            "dissipated": float(e[3]),
            "broken_bonds": int(round(e[4])) // 2,
        }

    def damage(self) -> np.ndarray:
        self._damage()
        return self._get(self.damage_f)

    def positions(self) -> np.ndarray:
        return self.spec.x + self.u.to_numpy()

    def displacements(self) -> np.ndarray:
        return self.u.to_numpy()

    def velocities(self) -> np.ndarray:
        return self.v.to_numpy()

    def strain_energy_density(self) -> np.ndarray:
        """Strain-energy density of the current displacement [J/m^3], (n,)."""
        self._current_strain_energy()
        return self._get(self.W)

    def bond_state(self) -> np.ndarray:
        return self.state.to_numpy()[: self.n_bonds].astype(bool)

    def set_displacement(self, u: np.ndarray):
        self._sums_current = False
        self.u.from_numpy(np.ascontiguousarray(u, dtype=self.u.to_numpy().dtype))

    def set_velocity(self, v: np.ndarray):
        self.v.from_numpy(np.ascontiguousarray(v, dtype=self.v.to_numpy().dtype))

    # ------------------------------------------------------------------ checkpoints
    _STATE_FIELDS = (
        "u",
        "v",
        "acc",
        "A",
        "Sp",
        "state",
        "W",
        "work",
        "diss",
        "bext",
        "damage_f",
        "lam",
        "fcur",
        "fold",
    )

    def get_state(self) -> dict:
        """The complete mutable state as NumPy arrays (exact copies of the fields) and
        scalars: everything a step reads besides the reference data built from the
        specimen, so that ``set_state`` on a fresh Solver of the same specimen continues
        bitwise like the original."""
        names = list(self._STATE_FIELDS)
        if self.model == "algorithm1":
            names += ["g_alg", "q_alg"]
        d = {k: self._get(getattr(self, k)) for k in names}
        d["t"] = np.float64(self.t)
        d["n_steps"] = np.int64(self.n_steps)
        d["dt"] = np.float64(self.dt)
        d["n"] = np.int64(self.n)
        d["n_bonds"] = np.int64(self.n_bonds)
        d["model"] = np.array(self.model)
        d["real"] = np.array("f64" if self.real == ti.f64 else "f32")
        d["adr_ready"] = np.int8(bool(getattr(self, "_adr_ready", False)))
        d["adr_first"] = np.int8(bool(getattr(self, "_adr_first", False)))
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
        names = list(self._STATE_FIELDS)
        if self.model == "algorithm1":
            names += ["g_alg", "q_alg"]
        arrays = {}
        for k in names:
            fld = getattr(self, k)
            want = self._get(fld)
            a = np.asarray(d[k])
            if a.shape != want.shape or a.dtype != want.dtype:
                raise ValueError(f"state field {k}: {a.dtype}{a.shape}, this solver has {want.dtype}{want.shape}")
            arrays[k] = np.ascontiguousarray(a)
        for k, a in arrays.items():
            self._put(getattr(self, k), a)
        self._sums_current = False
        self.t = float(d["t"])
        self.n_steps = int(d["n_steps"])
        self._adr_ready = bool(int(d["adr_ready"]))
        self._adr_first = bool(int(d["adr_first"]))
