"""Bond-based peridynamics (Silling 2000) on the same lattice, families and failure
bookkeeping as the conjugated-bond model: the model without its bond-pair term.

Energy per particle i and force density (micromodulus c_n [J/m^7], the lattice-calibrated
constant of ``cbpd_taichi.material``; w_ij = beta_ij V_j [m^3])::

    W_i = 1/4 sum_j c_n |xi_ij| s_ij^2 w_ij
    f_p = sum_j w_pj c_n s_pj e_pj

Failure: a bond breaks when its energy 1/2 c_n s^2 |xi| exceeds w_c (the paper's Eq. 39
without the pair term); with ``tension_only`` only stretched bonds break.
"""

import math

import taichi as ti

from . import bonds


@ti.data_oriented
class BondBased(bonds.BondModel):
    """Bond-based PD: one kernel per step (failure, force and both half kicks fused)."""

    name = "bond_based"
    label = "standard bond-based"
    has_pair = False
    fused = True
    needs_vhalf = True
    bench = {"skip": lambda n, m: None, "max_steps": lambda m: 200}

    @classmethod
    def fixed_nu(cls, plane):
        """Bond-based PD's Poisson's ratio: 1/4 in plane strain, 1/3 in plane stress."""
        return 0.25 if plane == "strain" else 1.0 / 3.0

    @classmethod
    def check_material(cls, mat, bad):
        fixed = cls.fixed_nu(mat.plane)
        if mat.nu is None:
            mat.nu = fixed
        elif abs(mat.nu - fixed) > 1e-9:
            bad(
                "nu",
                f"standard bond-based PD has a fixed Poisson's ratio nu = {fixed:.4g} in plane "
                f"{mat.plane}; got {mat.nu}. Use model: cbpd for other values.",
            )

    @classmethod
    def calibrate(cls, mat, lam, mu):
        """c_n = 12 (lambda' + mu) / (pi h delta^3) [J/m^7] (the continuum's), no pair term."""
        return 12.0 * (lam + mu) / (math.pi * mat.thickness * mat.delta**3), 0.0, "rotation"

    @ti.func
    def internal(self, p, fail: ti.template(), src: ti.template(), dt, vh: ti.template()):
        """Force density on p [N/m^3] of the displacement ``src`` and the energy density its
        bonds broken here dissipated [J/m^3]. With ``fail`` over-stretched bonds break before
        their force is used. The bond loop is branch-free (vectorised); a particle with a bond
        that breaks is redone in scalar code, which books the dissipated energy."""
        sv = self.s
        f = ti.Vector([0.0, 0.0], self.real)
        e_diss = ti.cast(0.0, self.real)
        cn = self.c_n
        up = src[p]
        n_brk = 0
        for b in range(sv.ref.row_ptr[p], sv.ref.row_ptr[p + 1]):
            st = sv.state.bond[b]
            j, xi, eta, y = bonds.bond(sv, b, src, up)
            il = sv.ref.ilen[b]
            s, sl = bonds.stretch(xi, eta, y, il)
            keep = st != 0
            if ti.static(fail):
                brk = (st == 1) & self._fail(s, il)
                keep = keep & (brk == 0)
                n_brk += ti.cast(brk, ti.i32)
            f += ti.select(keep, bonds.weight(sv, b) * sl, 0.0) * y
        if ti.static(fail):
            if n_brk > 0:  # rare: the particle again in scalar code, breaking bonds
                f *= 0.0
                for b in range(sv.ref.row_ptr[p], sv.ref.row_ptr[p + 1]):
                    st = sv.state.bond[b]
                    if st != 0:
                        j, xi, eta, y = bonds.bond(sv, b, src, up)
                        il = sv.ref.ilen[b]
                        s, sl = bonds.stretch(xi, eta, y, il)
                        w = bonds.weight(sv, b)
                        if st == 1 and self._fail(s, il):
                            sv.state.bond[b] = ti.u8(0)
                            # what it takes out of the mechanical energy (see ``CBPD._sums_rare`` in
                            # cbpd.py), from the bond at the start of the step, u_n = u - dt v_half:
                            # v_half from ``vh``, which this kernel does not write (the
                            # velocities ``v`` it does, so reading a neighbour's would race)
                            dv = ti.cast(dt, self.real) * (vh[j] - vh[p])
                            so, slo = bonds.stretch(xi, eta - dv, y - dv, il)
                            e_diss += 0.25 * cn * s * so * w / il
                        else:
                            f += (w * sl) * y
        f *= cn
        return f, e_diss

    @ti.func
    def strain_density(self, p):
        """Strain-energy density of p [J/m^3] (the stretch part only)."""
        return self.stretch_density(p)

    @ti.func
    def failure_energy(self, s, il, q):
        """The energy a bond's removal releases, 1/2 c_n s^2 |xi|, over |xi| (no pair term, q
        unused)."""
        return 0.5 * self.c_n * s * s

    @ti.func
    def _fail(self, s, il):
        """Bond-based failure: 0.5 c_n s^2 L > w_c, without the division."""
        return self.breaks(self.failure_energy(s, il, 0.0), s, il)
