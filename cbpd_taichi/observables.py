"""Observables of a solver's state: damage (paper Eq. 43), the energies the run books, the
strain-energy density and the bond-energy ratio (``ti.kernel``s over the solver's fields).

Fields read (see :class:`~cbpd_taichi.solver.Solver`): ``v`` [m/s], ``vol`` [m^3], ``W``
strain-energy density [J/m^3], ``work`` external work [J], ``diss`` dissipated energy [J],
``state`` bond state codes; written: ``W`` and ``damage_f`` (n,), damage [-] or the largest
bond energy / w_c [-].
"""

import taichi as ti

from .models import bonds


@ti.data_oriented
class Observables(bonds.SolverPart):
    def __init__(self, sv):
        super().__init__(sv)
        self.model = sv.m

    @ti.kernel
    def strain_energy(self):
        for p in range(self.n):
            self.W[p] = self.model.strain_density(p)

    @ti.kernel
    def bond_ratio(self):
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
                    s, _ = bonds.stretch(xi, eta, y, il)
                    e_bond = 0.5 * self.c_n * s * s / il
                    if ti.static(self.model.has_pair):
                        _, _, q_p, q_j = self.model.bond_terms(p, b, j, xi, eta, y)
                        e_bond += self.pair_fail * self.k_t * (q_p + q_j)
                    best = ti.max(best, e_bond / self.w_c)
            self.damage_f[p] = best

    @ti.kernel
    def damage(self):
        """Eq. 43: D_i = 1 - (intact weighted family) / (whole weighted family)."""
        for i in range(self.n):
            tot = ti.cast(0.0, self.real)
            ok = ti.cast(0.0, self.real)
            for b in range(self.row_ptr[i], self.row_ptr[i + 1]):
                tot += bonds.weight(self, b)
                ok += bonds.weight(self, b) * ti.cast(self.state[b] != 0, self.real)
            self.damage_f[i] = 1.0 - ok / tot if tot > 0 else 1.0

    @ti.kernel
    def energies(self) -> ti.types.vector(5, ti.f64):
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
