"""Bond kinematics shared by the models: bond vectors, stretch, the branch-free atan2 and
angle wrapping (``ti.func``s, inlined into the kernels that call them).

The functions that read the solver's fields take the solver ``sv`` (a
:class:`~cbpd_taichi.solver.Solver`; a model passes its ``self.s``) as their first argument:
``sv.ref.col`` (n_bonds,) i32 neighbour index, ``sv.ref.xi`` (n_bonds,) vec2 reference bond vector
xi = X_j - X_i [m], ``sv.ref.wgt`` (n_bonds,) f32 w = beta V_j [m^3], ``sv.real`` the real precision.

Then :class:`BondModel`, what every model is: its parameters, checks and calibration (host
side), its fields, its failure energy and its kernels' ``ti.func``s.
"""

import math

import taichi as ti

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
def angle(cr, dt):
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
def angle_small(cr, dt):
    """(atan2(cr, dt), ok): the series of atan t, t = cr / dt, to t^15, exact to rounding
    (truncation below t^17 / 17 < 1e-18) where ok: dt > 0 and |t| < 0.1, which holds for
    the bonds of a particle that has not rotated more than about 5 degrees. One
    division and a polynomial 4 multiply-adds deep, against two divisions for ``angle``."""
    t = cr / dt
    # the polynomial in z = t^2 by Estrin's scheme: a dependency chain of 4 multiply-adds
    # instead of Horner's 7 (the bond loops are bound by their latency, not their
    # instruction count)
    z = t * t
    z2 = z * z
    q0 = (1.0 - _A3 * z) + z2 * (_A5 - _A7 * z)
    q1 = (_A9 - _A11 * z) + z2 * (_A13 - _A15 * z)
    a = t * (q0 + (z2 * z2) * q1)
    return a, (dt > 0) & (ti.abs(cr) < 0.1 * dt)


@ti.func
def wrap(a):
    """Angle wrapped to (-pi, pi]."""
    return a - 2.0 * PI * ti.round(a / (2.0 * PI))


@ti.func
def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


@ti.func
def wrap1(a):
    """Wrap an angle known to lie in (-3 pi, 3 pi) to (-pi, pi] without rounding (selects,
    no branches)."""
    return a - ti.select(a > PI, 2.0 * PI, 0.0) + ti.select(a <= -PI, 2.0 * PI, 0.0)


@ti.func
def stretch(xi, eta, y, il):
    """Bond stretch s = |y| / L - 1 of y = xi + eta [-] and s / |y| [1/m], with
    il = 1 / L = 1 / |xi|, as s = (2 xi.eta + eta.eta) / ((|y| + L) L): no
    cancellation of |y| - L (|y| ~ 1e-3 m, |y| - L ~ 1e-7 m, which f32 cannot
    resolve), exactly 0 at eta = 0 in either precision, bitwise the same from both
    ends of the bond, and a single division for both numbers."""
    yy = y.dot(y)
    ly = ti.sqrt(yy)
    # (|y| + L) |y| / L = |y|^2 / L + |y|: one multiply-add after the square root
    sl = (2.0 * xi.dot(eta) + eta.dot(eta)) * il * il / (yy * il + ly)
    return sl * ly, sl


@ti.func
def bond(sv: ti.template(), b, ufield: ti.template(), ui):
    """Bond b of a particle with displacement ui: (j, xi, eta, y) with the reference
    vector xi [m], the relative displacement eta = u_j - u_i [m] (what f32 computes
    from, see ``stretch``) and the deformed vector y = xi + eta [m]."""
    j = sv.ref.col[b]
    xi = sv.ref.xi[b]
    eta = ufield[j] - ui
    return j, xi, eta, xi + eta


@ti.func
def bond_cross(sv: ti.template(), xi, eta, y):
    """xi x y (= xi x eta), in f32 from eta (see ``stretch``)."""
    c = ti.cast(0.0, sv.real)
    if ti.static(sv.real == ti.f64):
        c = cross(xi, y)
    else:
        c = cross(xi, eta)
    return c


@ti.func
def weight(sv: ti.template(), b):
    """w_b = beta V_j [m^3] of bond b in the real precision (stored in f32)."""
    return ti.cast(sv.ref.wgt[b], sv.real)


@ti.data_oriented
class BondModel:
    """What a model is (``cbpd_taichi.models``; one subclass per file, registered by name).

    **Host side** (class attributes and classmethods, read before any solver exists):

    * ``name`` (the scene's ``material.model`` and ``Solver(model=...)``), ``label`` (its
      name in the bench tables), ``reference`` (True: a kernel only, run with another
      model's material by ``Solver(model=...)``; not a ``material.model`` choice)
    * ``has_pair`` (a bond-pair term: ``k_t`` is used and ``bond_terms`` exists), ``fused``
      (the first half of each step may be fused into the force kernel of the step before,
      which needs ``internal`` to read the displacements only from its ``src`` argument),
      ``needs_vhalf`` (``internal`` reads the half-step velocities), ``state_fields`` (its
      own fields a checkpoint must hold), ``spirv_f64_problem`` (why it cannot run in f64 on
      a SPIR-V back end; None: it can)
    * ``fixed_nu(plane)``: the Poisson's ratio the model is bound to (None: free, the
      scene must give material.nu); ``check_material(mat, bad)``: its checks of the inputs
      (``bad(key, message)`` raises); ``calibrate(mat, lam, mu) -> (c_n, k_t, pair)``: its
      micro-constants from the 2D Lame constants; ``check_calibrated(mat)``: its checks of
      the calibrated material (stability)
    * ``field_reals(n, n_bonds) -> (per particle, per bond)``: the reals of its own fields,
      for the memory estimates (``cbpd_taichi.sizing``, ``cbpd_taichi.bench``); ``bench``:
      the bench's entry, ``None`` or ``{"skip": f(n, m) -> reason or None, "max_steps":
      f(m) -> int}``

    **Solver side**: ``Model(sv)`` with ``sv`` the :class:`~cbpd_taichi.solver.Solver`,
    kept as ``self.s``: the model reads the solver's fields there (``self.s.state.u``,
    ``self.s.state.bond``, ...), and holds its parameters (``c_n``, ``k_t``, ``stretch_pair``,
    ``inv_delta``, ``pair_fail``, ``w_c``, ``tension_only``, from ``sv.spec.material``)
    and its own fields (``allocate``) itself.

    The ``ti.func``s the solver's kernels call, for particle p (force densities [N/m^3],
    energy densities [J/m^3]):

    * ``internal(p, fail, src, dt, vh) -> (f, e_diss)``: internal force density of the
      displacement field ``src`` [m] and the energy density its bonds broken in this call
      dissipated; with ``fail`` the model's failure law breaks bonds; ``vh`` the half-step
      velocities v_{n+1/2} [m/s] that drifted ``src`` (where ``needs_vhalf``: the solver
      keeps them apart from ``v``, which its force kernel overwrites)
    * ``strain_density(p) -> W``: strain-energy density of the current displacement
    * ``failure_energy(s, il, q) -> e / L``: the energy a bond's removal releases [J/m^6]
      times its inverse length il = 1/|xi| (its stretch s, the bond-pair quantity q =
      Q_i + Q_j of ``bond_terms``; 0 without a pair term), which ``breaks`` compares with
      w_c / L: the one statement of the model's failure energy, used by its kernels and by
      the observables (``bond_energy``)
    * ``kd_extra(i)``: model state updated in the first half of a step (after the drift)
    * ``after_force(p)``: model state updated after the force of a step
    * ``bond_terms(p, b, j, xi, eta, y) -> (g_pj, g_jp, Q_p, Q_j)`` where ``has_pair``
    * ``adr_stiffness(i, b, L, w)``: the bond's part of ADR's fictitious density

    and on the host ``first_pass(fail, dt, src)``, the kernels a step runs before the force
    kernel (``geometry_pass`` runs it without failure on the current displacement), and
    ``reset()``, which zeroes the model's state.
    """

    name = ""
    label = ""
    has_pair = False
    fused = True
    needs_vhalf = False
    reference = False
    state_fields: tuple = ()
    spirv_f64_problem: str | None = None
    bench = None

    # ---------------------------------------------------------------- host side
    @classmethod
    def fixed_nu(cls, plane: str):
        """The Poisson's ratio this model is bound to in ``plane`` (None: any)."""
        return None

    @classmethod
    def check_material(cls, mat, bad):
        """Checks of the material inputs (``bad(key, message)`` raises MaterialError)."""

    calibrate = None  # classmethod (mat, lam, mu) -> (c_n, k_t, pair) of a material.model choice

    @classmethod
    def check_calibrated(cls, mat):
        """Checks of the calibrated material ``mat`` (raise MaterialError)."""

    @classmethod
    def field_reals(cls, n, n_bonds):
        """Reals of the model's own fields: (per particle, per bond)."""
        return 0, 0

    # ---------------------------------------------------------------- solver side
    def __init__(self, sv):
        self.s = sv  # the solver: its fields and sizes (self.s.state.u, self.s.state.bond, self.s.n)
        self.n, self.real = sv.n, sv.real
        mat = sv.spec.material
        # the parameters of the kernels (Python numbers, compiled in as constants): a
        # parameter changed here before a kernel's first call (tests change w_c) is the one
        # that kernel uses
        self.c_n = float(mat.c_n)
        self.k_t = float(mat.k_t) if self.has_pair else 0.0
        # the bond-pair term on the bonds' stretches (k_t < 0) instead of their rotations
        self.stretch_pair = self.has_pair and mat.pair == "stretch"
        self.inv_delta = 1.0 / float(mat.delta)
        # share of a bond's pair terms k_t/2 (Q_i + Q_j) in its failure energy: all of them
        # (what its removal releases, so a crack dissipates G_c per area) or half (paper Eq. 39)
        self.pair_fail = 0.25 if mat.bond_energy == "eq39" else 0.5
        self.w_c = float(mat.w_c)
        self.tension_only = bool(mat.tension_only)
        self.allocate()

    def allocate(self):
        """Allocate the model's own fields (none)."""

    def reset(self):
        """Zero the model's state (none)."""

    def first_pass(self, fail: bool, dt: float, src):
        """Kernels a step runs before its force kernel (none)."""

    @ti.func
    def kd_extra(self, i):
        pass

    @ti.func
    def after_force(self, p):
        pass

    @ti.func
    def breaks(self, e_l, s, il):
        """Whether a bond of failure energy ``e_l`` (``failure_energy``), stretch s and inverse
        length il breaks: e / L > w_c / L (with ``tension_only`` only a stretched bond)."""
        crit = e_l > self.w_c * il
        if ti.static(self.tension_only):
            crit = crit & (s > 0)
        return crit

    @ti.func
    def bond_energy(self, p, b):
        """(failure energy / L, stretch, il) of bond b of p in the current displacement."""
        sv = self.s
        up = sv.state.u[p]
        j, xi, eta, y = bond(sv, b, sv.state.u, up)
        il = sv.ref.ilen[b]
        s, _ = stretch(xi, eta, y, il)
        q = s * 0.0
        if ti.static(self.has_pair):
            _, _, q_p, q_j = self.bond_terms(p, b, j, xi, eta, y)
            q = q_p + q_j
        return self.failure_energy(s, il, q), s, il

    @ti.func
    def adr_stiffness(self, i, b, L, w):
        """Bond b's part of ADR's fictitious density lambda_i / dt^2: w c_n / |xi|."""
        return w * (self.c_n / L)

    @ti.func
    def stretch_density(self, p):
        """The stretch part of the strain-energy density of p [J/m^3]: 1/4 sum_j c_n |xi| s^2 w
        over the intact bonds of the current displacement (a vectorised loop)."""
        sv = self.s
        e = ti.cast(0.0, self.real)
        up = sv.state.u[p]
        for b in range(sv.ref.row_ptr[p], sv.ref.row_ptr[p + 1]):
            xi = sv.ref.xi[b]
            eta = sv.state.u[sv.ref.col[b]] - up
            il = sv.ref.ilen[b]
            s, _ = stretch(xi, eta, xi + eta, il)
            w = weight(sv, b)
            e += ti.select(sv.state.bond[b] != 0, 0.25 * self.c_n * s * s * w / il, 0.0)
        return e


#: what ``register`` requires of a model: (attribute, what it is); ``calibrate`` only of a
#: material.model choice (not ``reference``)
REQUIRED = (
    ("name", "a non-empty str, the material.model / Solver(model=...) name"),
    ("label", "a non-empty str, its name in the bench tables"),
    ("internal", "ti.func internal(p, fail, src, dt, vh) -> (force density, dissipated energy density)"),
    ("strain_density", "ti.func strain_density(p) -> strain-energy density"),
    ("failure_energy", "ti.func failure_energy(s, il, q) -> the energy a bond's removal releases / L"),
)


def missing(cls) -> list[str]:
    """What ``cls`` lacks of a model (``REQUIRED``; ``calibrate`` for a material.model choice)."""
    out = [f"{k} ({what})" for k, what in REQUIRED if not getattr(cls, k, None)]
    if not cls.reference and getattr(cls, "calibrate", None) is None:
        out.append(
            "calibrate (classmethod calibrate(mat, lam, mu) -> (c_n, k_t, pair), or reference = True "
            "for a kernel that runs with another model's material)"
        )
    if cls.has_pair and not getattr(cls, "bond_terms", None):
        out.append("bond_terms (ti.func of a model with has_pair)")
    return out
