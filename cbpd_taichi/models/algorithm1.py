"""The paper's Algorithm 1: the conjugated-bond model as a double loop over the bond pairs
of each family with an arccos per pair (O(family^2)), the reference the O(N) model of
``cbpd_taichi.models.cbpd`` is tested against (rotation form only).

Energy per particle i, with dtheta_jik the change of the angle between bonds ij and ik::

    W_i = 1/4 sum_j c_n |xi_ij| s_ij^2 w_ij + 1/4 k_t sum_j sum_k w_ij w_ik dtheta_jik^2

which equals the O(N) form 1/2 k_t (S0 S2 - S1^2) (docs/theory.md, "The exact O(N) form of
the bond-pair term").
"""

import taichi as ti

from .. import layout
from . import bonds


@ti.data_oriented
class Algorithm1(bonds.BondModel):
    """Algorithm 1 of the paper. A step keeps three kernels (kick and drift, the pair loop,
    forces and kick); bonds that exceed the failure energy break for the next step.

    Fields: ``g_alg``, ``q_alg`` (n_bonds,): per bond b = i->j, g_b = sum_k w_ik
    (dphi_ij - dphi_ik) [m^3 rad] and q_b = sum_k w_ik dtheta_jik^2 [m^3 rad^2]."""

    name = "algorithm1"
    label = "Algorithm 1 (paper)"
    has_pair = True
    fused = False
    reference = True  # a kernel reference (run with a cbpd material), not a scene's material.model
    state_fields = ("g_alg", "q_alg")
    spirv_f64_problem = (
        "the Algorithm-1 reference kernel needs acos in f64, which Taichi's SPIR-V back ends (Vulkan, "
        "Metal, OpenGL) do not have. Fix: --precision f32 on this back end, or --arch cuda (or cpu) for f64."
    )

    @staticmethod
    def bench_skip(n, m):
        """Why the bench does not time Algorithm 1 on a lattice of n particles (None: it does)."""
        if n > 50_000:
            return (
                "skipped for the 100k and 1M lattices: O(family^2) pair loop with two acos per pair "
                "(~2 s per step at 100k, m = 3, on a 2-core CPU)"
            )
        return None

    bench = {"skip": bench_skip, "max_steps": lambda m: 20 if m <= 3 else 2}

    @classmethod
    def field_reals(cls, n, n_bonds):
        """g_alg and q_alg per bond."""
        return 0, 2

    def __init__(self, sv):
        if sv.spec.material.pair == "stretch":
            raise ValueError(
                "the Algorithm-1 reference kernel has the rotation form of the bond-pair term only; "
                "this material uses the stretch form (k_t < 0). Fix: material.pair_term: rotation."
            )
        super().__init__(sv)

    def allocate(self):
        nb = max(self.s.n_bonds, 1)
        self.g_alg = layout.scalar(self.real, nb)
        self.q_alg = layout.scalar(self.real, nb)

    def first_pass(self, fail: bool, dt: float, src):
        self.s.launch("m._pairs", self._pairs)

    @ti.kernel
    def _pairs(self):
        """Reference: the paper's Algorithm 1, a double loop over bond pairs with an
        arccos per pair (O(family^2)). As printed it sums *unsigned* angle changes
        theta_jik - theta0_jik, which is not the gradient of its own energy; here
        each pair's term gets its sign from the geometry (the sign of the deformed
        cross product y_ij x y_ik), which makes it equal to dphi_ik - dphi_ij.
        Stores g_b = sum_k w_ik (dphi_ij - dphi_ik) and q_b = sum_k w_ik (dtheta)^2."""
        for i in range(self.n):
            xi_i = self.s.ref.X[i]
            ui = self.s.state.u[i]
            for b in range(self.s.ref.row_ptr[i], self.s.ref.row_ptr[i + 1]):
                g = ti.cast(0.0, self.real)
                q = ti.cast(0.0, self.real)
                if self.s.state.bond[b]:
                    j = self.s.ref.col[b]
                    xj = self.s.ref.X[j] - xi_i
                    yj = xj + self.s.state.u[j] - ui
                    for c in range(self.s.ref.row_ptr[i], self.s.ref.row_ptr[i + 1]):
                        if c != b and self.s.state.bond[c]:
                            k = self.s.ref.col[c]
                            xk = self.s.ref.X[k] - xi_i
                            yk = xk + self.s.state.u[k] - ui
                            c0 = ti.math.clamp(xj.dot(xk) / (xj.norm() * xk.norm()), -1.0, 1.0)
                            c1 = ti.math.clamp(yj.dot(yk) / (yj.norm() * yk.norm()), -1.0, 1.0)
                            dth = ti.acos(c1) - ti.acos(c0)
                            sgn = ti.math.sign(bonds.cross(yj, yk))
                            g -= bonds.weight(self.s, c) * sgn * dth
                            q += bonds.weight(self.s, c) * dth * dth
                self.g_alg[b] = g
                self.q_alg[b] = q

    @ti.func
    def bond_terms(self, p, b, j, xi, eta, y):
        """(g_pj, g_jp, Q_p, Q_j) of bond b = p->j from the pair loop."""
        g_pj = ti.cast(0.0, self.real)
        g_jp = ti.cast(0.0, self.real)
        q_p = ti.cast(0.0, self.real)
        q_j = ti.cast(0.0, self.real)
        rb = self.s.ref.rev[b]
        g_pj, g_jp = self.g_alg[b], self.g_alg[rb]
        q_p, q_j = self.q_alg[b], self.q_alg[rb]
        return g_pj, g_jp, q_p, q_j

    @ti.func
    def internal(self, p, fail: ti.template(), src: ti.template(), dt, vh: ti.template()):
        """Force density on p [N/m^3] of the current displacement ``u`` (this model's step is
        not fused, so ``src`` is ``u``); with ``fail`` bonds over the failure energy break for
        the next step (with ``tension_only`` only stretched bonds; nothing is booked as
        dissipated: the reference kernel is for forces)."""
        f = ti.Vector([0.0, 0.0], self.real)
        e_diss = ti.cast(0.0, self.real)
        kt = self.k_t
        cn = self.c_n
        up = self.s.state.u[p]
        for b in range(self.s.ref.row_ptr[p], self.s.ref.row_ptr[p + 1]):
            if self.s.state.bond[b]:
                j, xi, eta, y = bonds.bond(self.s, b, self.s.state.u, up)
                il = self.s.ref.ilen[b]
                s, sl = bonds.stretch(xi, eta, y, il)
                w = bonds.weight(self.s, b)
                fb = (cn * sl) * y
                g_pj, g_jp, q_p, q_j = self.bond_terms(p, b, j, xi, eta, y)
                fb += kt * (g_pj + g_jp) / y.dot(y) * ti.Vector([-y[1], y[0]])
                if ti.static(fail):
                    if self.breaks(self.failure_energy(s, il, q_p + q_j), s, il) and self.s.state.bond[b] == 1:
                        self.s.state.bond[b] = ti.u8(0)
                f += w * fb
        return f, e_diss

    @ti.func
    def failure_energy(self, s, il, q):
        """The energy a bond's removal releases over its length [J/m^7]: 1/2 c_n s^2 |xi| +
        pair_fail k_t q, q = Q_i + Q_j from the pair loop, over |xi| (the O(N) model's
        rotation form)."""
        return 0.5 * self.c_n * s * s + self.pair_fail * self.k_t * q * il

    @ti.func
    def strain_density(self, p):
        """Strain-energy density of p [J/m^3]: the stretch part plus 1/4 k_t sum_j w_ij q_ij."""
        e = ti.cast(0.0, self.real)
        s2 = ti.cast(0.0, self.real)
        up = self.s.state.u[p]
        for b in range(self.s.ref.row_ptr[p], self.s.ref.row_ptr[p + 1]):  # one loop, as the stretch part's
            xi = self.s.ref.xi[b]
            eta = self.s.state.u[self.s.ref.col[b]] - up
            il = self.s.ref.ilen[b]
            s, _ = bonds.stretch(xi, eta, xi + eta, il)
            w = bonds.weight(self.s, b)
            e += ti.select(self.s.state.bond[b] != 0, 0.25 * self.c_n * s * s * w / il, 0.0)
            s2 += ti.select(self.s.state.bond[b] != 0, w * self.q_alg[b], 0.0)
        e += 0.25 * self.k_t * s2
        return e
