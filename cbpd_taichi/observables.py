"""Observables of a solver's state: damage (paper Eq. 43), the energies the run books, the
strain-energy density and the bond-energy ratio (``ti.kernel``s over the solver's fields).

Fields read, on the solver ``self.s`` (see :class:`~cbpd_taichi.solver.Solver`): ``v``
[m/s], ``vol`` [m^3], ``W`` strain-energy density [J/m^3], ``work`` external work [J],
``diss`` dissipated energy [J], ``state`` bond state codes, ``row_ptr``, ``wgt``; the model
``self.m`` gives the strain-energy density and each bond's failure energy. Written: ``W`` and
``damage_f`` (n,), damage [-] or the largest bond energy / w_c [-].
"""

import taichi as ti

from .models import bonds


@ti.data_oriented
class Observables:
    def __init__(self, sv):
        self.s = sv  # the solver
        self.m = sv.m  # its model
        self.n, self.real = sv.n, sv.real

    @ti.kernel
    def strain_energy(self):
        for p in range(self.n):
            self.s.state.W[p] = self.m.strain_density(p)

    @ti.kernel
    def bond_ratio(self):
        """Largest failure energy / w_c over the intact breakable bonds of each particle that
        can break (the model's ``failure_energy``; with tension_only a compressed bond cannot,
        its ratio is 0)."""
        sv, m = self.s, self.m
        for p in range(self.n):
            best = ti.cast(0.0, self.real)
            for b in range(sv.ref.row_ptr[p], sv.ref.row_ptr[p + 1]):
                if sv.state.bond[b] == 1:
                    e_l, s, il = m.bond_energy(p, b)
                    r = e_l / (m.w_c * il)
                    if ti.static(m.tension_only):
                        r = ti.select(s > 0, r, 0.0)
                    best = ti.max(best, r)
            sv.state.damage_f[p] = best

    @ti.kernel
    def damage(self):
        """Eq. 43: D_i = 1 - (intact weighted family) / (whole weighted family)."""
        sv = self.s
        for i in range(self.n):
            tot = ti.cast(0.0, self.real)
            ok = ti.cast(0.0, self.real)
            for b in range(sv.ref.row_ptr[i], sv.ref.row_ptr[i + 1]):
                tot += bonds.weight(sv, b)
                ok += bonds.weight(sv, b) * ti.cast(sv.state.bond[b] != 0, self.real)
            sv.state.damage_f[i] = 1.0 - ok / tot if tot > 0 else 1.0

    @ti.kernel
    def energies(self) -> ti.types.vector(5, ti.f64):
        sv = self.s
        out = ti.Vector([0.0, 0.0, 0.0, 0.0, 0.0], ti.f64)
        for i in range(self.n):
            vi = ti.cast(sv.state.v[i], ti.f64)
            out[0] += 0.5 * sv.rho * sv.ref.vol[i] * vi.norm_sqr()
            out[1] += ti.cast(sv.ref.vol[i] * sv.state.W[i], ti.f64)
            out[2] += sv.state.work[i]
            out[3] += sv.state.diss[i]
        for i in range(self.n):  # broken directed bonds, one reduction per particle
            nb = 0
            for b in range(sv.ref.row_ptr[i], sv.ref.row_ptr[i + 1]):
                nb += ti.cast(sv.state.bond[b] == 0, ti.i32)
            out[4] += ti.cast(nb, ti.f64)
        return out
