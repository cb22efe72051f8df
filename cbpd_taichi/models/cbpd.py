"""The conjugated-bond model (Zhou et al. 2017) in its O(N) form: bond-pair sums, force,
energy-based failure and energy density, for the solver of ``cbpd_taichi.solver``.

Energy of the discrete model (docs/theory.md, "Energy" and "The exact O(N) form of the
bond-pair term"), per particle i::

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
on every family, intact or damaged (docs/theory.md, "The stretch form above nu = 1/4").
"""

import taichi as ti

from . import bonds


@ti.data_oriented
class CBPD(bonds.BondModel):
    """Conjugated-bond peridynamics, O(N) form (docs/theory.md), rotation or stretch
    form of the bond-pair term (``Material.pair``). A step is two kernels: ``_sums`` (the
    failure test, the sums S0, S1, S2 and the stretch force) and the solver's force kernel,
    which calls ``internal`` (the bond-pair force from the sums).

    Fields (its own, ``allocate``): ``A`` and ``Sp`` (n,) vec4, the sums of this step and the
    previous one with each particle's reference rotation psi; ``fs`` (n,) vec2, the stretch
    force density of the first pass [N/m^3]. The solver's fields are read as ``self.s.<name>``
    (``cbpd_taichi.solver.Solver``)."""

    name = "cbpd"
    label = "conjugated bond, O(N)"
    has_pair = True
    fused = True
    # the sums of the current step and the previous one (each particle's reference rotation
    # psi with them): read by the next step, so a checkpoint holds them
    state_fields = ("A", "Sp")
    bench = {"skip": lambda n, m: None, "max_steps": lambda m: 200}

    # ---------------------------------------------------------------- host side
    @classmethod
    def check_material(cls, mat, bad):
        if mat.nu is None:
            bad("nu", "is missing: add material.nu (Poisson's ratio, -1 < nu < 0.5).")

    @classmethod
    def calibrate(cls, mat, lam, mu):
        """(c_n, k_t, pair form) of ``cbpd_taichi.material.calibrate``: on the lattice's stencil
        (calibration lattice) or the corrected closed forms (continuum); the stretch form of
        the pair term where the rotation form's k_t would be negative (pair_term auto)."""
        from ..material import calibrate

        st = mat.stencil() if mat.calibration == "lattice" else None
        return calibrate(lam, mu, mat.thickness, mat.delta, mat.calibration, mat.pair_term, st)

    @classmethod
    def check_calibrated(cls, mat):
        """A negative k_t: the rotation form must be within the lattice's stability limit in nu,
        the stretch form must leave a positive bond stiffness factor."""
        from ..material import MaterialError, pair_bond_coefficient

        if mat.k_t >= 0 or not mat.nu_check:
            return
        if mat.pair == "rotation":
            limit = mat.nu_stable_max()
            if mat.nu > limit:
                raise MaterialError(
                    f"nu = {mat.nu:g} is beyond the stability limit nu <= {limit:.3f} of the rotation form "
                    f"of the bond-pair term on this lattice ({mat.lattice}, m = {mat.delta / mat.dx:g}, "
                    f"family rule {mat.family_rule}, plane {mat.plane}): its negative stiffness k_t makes "
                    f"the lattice unstable and an explicit run would blow up. Use material.pair_term: auto "
                    f"(the stretch form, stable for every nu < 0.5), or nu <= {limit:.3f} (see `python -m "
                    f"cbpd_taichi calibrate`).",
                    "nu",
                )
        else:
            coef = pair_bond_coefficient(mat.c_n, mat.k_t, mat.stencil(), mat.thickness, mat.delta)
            if coef <= 0:
                raise MaterialError(
                    f"nu = {mat.nu:g}: the stretch form of the bond-pair term leaves a bond stiffness "
                    f"factor {coef:.3g} <= 0 on this lattice, so the energy would not be positive. Use a "
                    f"smaller nu or a larger horizon.",
                    "nu",
                )

    @classmethod
    def field_reals(cls, n, n_bonds):
        """A, Sp (4 reals each) and fs (2) per particle."""
        return 10, 0

    # ---------------------------------------------------------------- solver side
    def allocate(self):
        r, n = self.real, self.n
        # packed per-particle angle state, one gather per neighbour: A = (S0 [m^3],
        # S1 [m^3 rad], S2 [m^3 rad^2], psi [rad]) of this step; Sp = (S0, S1, S2) of the
        # previous step in the current psi frame, and psi (stretch form: stretches for rotations)
        self.A = ti.Vector.field(4, r, n)
        self.Sp = ti.Vector.field(4, r, n)
        # within a step: the stretch force density of the first bond pass [N/m^3], read by
        # the second
        self.fs = ti.Vector.field(2, r, n)

    def reset(self):
        self.A.fill(0)
        self.Sp.fill(0)

    def first_pass(self, fail: bool, dt: float, src):
        self.s.launch("m._sums", self._sums, bool(fail), dt, src)

    @ti.func
    def kd_extra(self, i):
        """After the drift: the reference rotation psi moves to the mean bond rotation
        (docs/theory.md, "The exact O(N) form of the bond-pair term", finite rotations)."""
        sp = self.Sp[i]
        if sp[0] > 0:
            dpsi = sp[1] / sp[0]
            psi = sp[3] + dpsi
            if ti.static(not self.stretch_pair):
                psi = bonds.wrap(psi)
            # the previous sums, seen from the new reference rotation; there S1 is 0
            # (the mean rotation), stored as exactly 0, which ``_bond_fail`` relies on
            self.Sp[i] = ti.Vector([sp[0], 0.0, sp[2] - 2 * dpsi * sp[1] + dpsi * dpsi * sp[0], psi])

    @ti.func
    def after_force(self, p):
        self.Sp[p] = self.A[p]

    @ti.func
    def internal(self, p, fail: ti.template(), src: ti.template(), dt, vh: ti.template()):
        """Force density on p [N/m^3]: the stretch part of ``_sums`` plus the bond-pair part,
        from the displacement ``src`` that ``_sums`` used (bonds break in ``_sums``, so the
        dissipated energy is 0 here)."""
        f = ti.Vector([0.0, 0.0], self.real)
        e_diss = ti.cast(0.0, self.real)
        kt = self.k_t
        fr, n_big = self._pair_force(p, src, True)
        if ti.static(self.stretch_pair):
            f = self.fs[p] + (kt * self.inv_delta) * fr
        else:
            if n_big > 0:
                fr, n_big = self._pair_force(p, src, False)
            f = self.fs[p] + kt * fr
        return f, e_diss

    @ti.func
    def strain_density(self, p):
        """Strain-energy density of p [J/m^3]: the stretch part from the bonds, the bond-pair
        part 1/2 k_t (S0 S2 - S1^2) from the sums of the last geometry pass, which the solver
        keeps current."""
        e = self.stretch_density(p)
        a = self.A[p]
        e += 0.5 * self.k_t * (a[0] * a[2] - a[1] * a[1])
        return e

    @ti.func
    def bond_terms(self, p, b, j, xi, eta, y):
        """(g_pj, g_jp, Q_p, Q_j) of bond b = p->j from the O(N) sums (Q in the units of the
        sums: the bond's pair weight, |xi|/delta in the stretch form, is ``failure_energy``'s)."""
        g_pj = ti.cast(0.0, self.real)
        g_jp = ti.cast(0.0, self.real)
        q_p = ti.cast(0.0, self.real)
        q_j = ti.cast(0.0, self.real)
        ap, aj = self.A[p], self.A[j]
        il = self.s.ref.ilen[b]
        s, sl = bonds.stretch(xi, eta, y, il)
        r, ok = self._pair_var(xi, eta, y, s, False)
        d_p = self._rel(r, ap[3])
        d_j = self._rel(r, aj[3])  # the same rotation in j's frame
        g_pj = ap[0] * d_p - ap[1]
        g_jp = aj[0] * d_j - aj[1]
        q_p = ap[2] - 2 * d_p * ap[1] + d_p * d_p * ap[0]
        q_j = aj[2] - 2 * d_j * aj[1] + d_j * d_j * aj[0]
        return g_pj, g_jp, q_p, q_j

    @ti.func
    def _pair_var(self, xi, eta, y, s, small: ti.template()):
        """(x, ok): the bond's pair variable, its rotation dphi [rad] (rotation form; with
        ``small`` the series, ok where it applies) or its stretch s [-] (stretch form)."""
        x = s * 0.0
        ok = 1
        if ti.static(self.stretch_pair):
            x = s
        else:
            cr = bonds.bond_cross(self.s, xi, eta, y)
            dd = xi.dot(y)
            if ti.static(small):
                x, ok = bonds.angle_small(cr, dd)
            else:
                x = bonds.angle(cr, dd)
        return x, ok

    @ti.func
    def _rel(self, x, psi):
        """The pair variable x relative to a particle's reference value psi: wrapped to
        (-pi, pi] for rotations, a plain difference for stretches."""
        d = x - psi
        if ti.static(not self.stretch_pair):
            d = bonds.wrap1(d)
        return d

    @ti.func
    def _pair_w(self, w, il):
        """Weight of a bond in the pair sums [m^3]: w (rotation form), w |xi| / delta (stretch)."""
        q = w
        if ti.static(self.stretch_pair):
            q = w * self.inv_delta / il
        return q

    @ti.func
    def failure_energy(self, s, il, q):
        """The energy a bond's removal releases over its length L = 1/il [J/m^7]: its stretch
        energy 1/2 c_n s^2 |xi| and its pair energy pair_fail k_t q g (q = Q_i + Q_j, its pair
        weight g 1 in the rotation form, |xi|/delta in the stretch form), over L: with
        pair_fail = 1/2 what its removal releases (removing bond j from i's sums lowers
        S0 S2 - S1^2 by q_j Q_i exactly), with 1/4 the paper's Eq. 39."""
        qs = il
        if ti.static(self.stretch_pair):
            qs = ti.cast(self.inv_delta, self.real)
        return 0.5 * self.c_n * s * s + self.pair_fail * self.k_t * q * qs

    @ti.func
    def _bond_fail(self, s, il, d, d_j, sp_i, sp_j):
        """Energy-based failure test of an intact breakable bond (Eqs. 39-42), its
        bond-pair part from the previous step's sums: w_bond / L > w_c / L, the same
        comparison without a division. It reads only numbers that are bitwise the same
        from both ends of the bond, so both ends take the same decision. The previous
        sums are in each end's current psi frame, where S1 = 0 (``_kd``); so
        Q = S2 - 2 d S1 + d^2 S0 = S2 + d^2 S0, one gather fewer."""
        q = (sp_i[2] + d * d * sp_i[0]) + (sp_j[2] + d_j * d_j * sp_j[0])
        return self.breaks(self.failure_energy(s, il, q), s, il)

    @ti.func
    def adr_stiffness(self, i, b, L, w):
        """Bond b's part of ADR's fictitious density: w (c_n/|xi| + 2|k_t| S0_i/|xi|^2) in the
        rotation form (S0 of the current sums), w c_n/|xi| in the stretch form (its pair term
        only lowers the stiffness, see ``Material.stable_dt``)."""
        acc = w * self.c_n / L
        if ti.static(not self.stretch_pair):
            acc = w * (self.c_n / L + 2.0 * ti.abs(self.k_t) * self.A[i][0] / (L * L))
        return acc

    @ti.kernel
    def _sums(self, fail: ti.template(), dt: ti.f64, src: ti.template()):
        """First bond pass of the O(N) model: bond rotations dphi, the sums S0, S1, S2
        (docs/theory.md, "Forces") and the stretch part of the force; with ``fail``, first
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
        force / c_n, bonds that break, bonds the series cannot take (``small``)). The sums
        are over the bonds intact at the start of the step: where a bond breaks, ``_sums``
        replaces them by ``_sums_rare``'s."""
        s0 = ti.cast(0.0, self.real)
        s1 = ti.cast(0.0, self.real)
        s2 = ti.cast(0.0, self.real)
        fs = ti.Vector([0.0, 0.0], self.real)
        n_rare = 0
        n_big = 0
        ui = src[i]
        sp_i = self.Sp[i]
        psi_i = sp_i[3]
        for b in range(self.s.ref.row_ptr[i], self.s.ref.row_ptr[i + 1]):
            st = self.s.state.bond[b]
            j, xi, eta, y = bonds.bond(self.s, b, src, ui)
            il = self.s.ref.ilen[b]
            s, sl = bonds.stretch(xi, eta, y, il)
            # the bond's rotation (or stretch): bitwise the same seen from either end
            # (cross and dot products are unchanged when both vectors flip); then
            # relative to each end's psi
            keep = st != 0
            r, ok = self._pair_var(xi, eta, y, s, small)
            if ti.static(small and not self.stretch_pair):
                n_big += ti.cast(keep & (ok == 0), ti.i32)
            d = self._rel(r, psi_i)
            if ti.static(fail):
                # counted only: a particle with a bond that breaks is redone by
                # ``_sums_rare``, so the sums need not wait for the test
                sp_j = self.Sp[j]
                brk = keep & (st == 1) & self._bond_fail(s, il, d, self._rel(r, sp_j[3]), sp_i, sp_j)
                n_rare += ti.cast(brk, ti.i32)
            w = bonds.weight(self.s, b)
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
        for b in range(self.s.ref.row_ptr[i], self.s.ref.row_ptr[i + 1]):
            st = self.s.state.bond[b]
            if st != 0:
                j, xi, eta, y = bonds.bond(self.s, b, src, ui)
                il = self.s.ref.ilen[b]
                s, sl = bonds.stretch(xi, eta, y, il)
                r, ok_ = self._pair_var(xi, eta, y, s, False)
                if ti.static(not self.stretch_pair):
                    if small:  # the rotation of the vector loop, bit for bit
                        r, ok_ = self._pair_var(xi, eta, y, s, True)
                d = self._rel(r, psi_i)
                w = bonds.weight(self.s, b)
                q = self._pair_w(w, il)
                broke = False
                if ti.static(fail):
                    if st == 1:
                        sp_j = self.Sp[j]
                        broke = self._bond_fail(s, il, d, self._rel(r, sp_j[3]), sp_i, sp_j)
                # the bond at the start of the step: u_old = u - dt v_half
                dtr = ti.cast(dt, self.real)
                etao = eta - dtr * (self.s.state.v[j] - self.s.state.v[i])
                yo = y - dtr * (self.s.state.v[j] - self.s.state.v[i])
                so, slo = bonds.stretch(xi, etao, yo, il)
                ro, ok_ = self._pair_var(xi, etao, yo, so, False)
                do = self._rel(ro, psi_i)
                dd = self._rel(d, do)
                if broke:
                    self.s.state.bond[b] = ti.u8(0)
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
            self.s.state.diss[i] += self.s.ref.vol[i] * e_diss
        return s0, s1, s2, fs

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
        for b in range(self.s.ref.row_ptr[p], self.s.ref.row_ptr[p + 1]):
            st = self.s.state.bond[b]
            j, xi, eta, y = bonds.bond(self.s, b, src, up)
            aj = self.A[j]
            if ti.static(self.stretch_pair):
                s, sl = bonds.stretch(xi, eta, y, self.s.ref.ilen[b])
                d_p = s - ap[3]
                d_j = s - aj[3]  # the same stretch in j's frame
                g = (ap[0] * d_p - ap[1]) + (aj[0] * d_j - aj[1])  # g_pj + g_jp
                # (k_t / delta) (g_pj + g_jp) e, e = y / |y| (sl / s = 1 / |y| is not
                # defined at s = 0)
                c = ti.select(st != 0, bonds.weight(self.s, b) * g / y.norm(), 0.0)
                f += c * y
            else:
                r, ok = self._pair_var(xi, eta, y, eta[0] * 0.0, small)
                if ti.static(small):
                    n_big += ti.cast((st != 0) & (ok == 0), ti.i32)
                d_p = bonds.wrap1(r - ap[3])
                d_j = bonds.wrap1(r - aj[3])  # the same rotation in j's frame
                g = (ap[0] * d_p - ap[1]) + (aj[0] * d_j - aj[1])  # g_pj + g_jp
                # k_t (g_pj + g_jp) e_perp / |y|, e_perp = (-y1, y0) / |y|
                c = ti.select(st != 0, bonds.weight(self.s, b) * g / y.dot(y), 0.0)
                f += c * ti.Vector([-y[1], y[0]])
        return f, n_big
