"""A model of your own: bond-based peridynamics with a 1/r influence function, registered and run.

A model is a ``BondModel`` subclass (cbpd_taichi/models/bonds.py) with a ``name``, a
``label`` and three ``ti.func``s, ``failure_energy`` (the energy a bond's removal releases /
|xi|), ``internal`` (the force density on particle p [N/m^3] and the energy its broken bonds
dissipated [J/m^3]) and ``strain_density`` [J/m^3]; it reads the solver's fields as
``self.s.<name>``; ``models.register`` makes the solver take it by name. This one is bond-based PD with the micromodulus

    c(xi) = 2/3 c_n delta / |xi|   [J/m^7],   W_i = 1/4 sum_j c(xi_ij) |xi_ij| s_ij^2 w_ij,

c_n the constant micromodulus of bond-based PD, so that in the continuum both have the same
stiffness (the integral of c(r) r^2 over the horizon is c_n delta^3 / 3 in either), while on
the lattice the near bonds weigh more. No failure, for brevity (bonds stay intact).

What it shows: a homogeneous uniaxial strain eps (u_x = eps x) stores, in the plate's interior,
the energy density W = 1/2 C11 eps^2 of the continuum (C11 = lambda + 2 mu; bond-based PD has
nu = 1/4 in plane strain) with either micromodulus, up to the lattice's discreteness; and the
new model steps: a plate set expanding conserves kinetic + strain energy.

Units: SI (m, s, Pa, J). Run from the repository root: ``PYTHONPATH=. python examples/custom_model.py``
(``CBPD_EXAMPLE_TINY=1``: a smaller plate and fewer steps).
"""

import math
import os

import numpy as np
import taichi as ti

import cbpd_taichi as cb
from cbpd_taichi import models, schema
from cbpd_taichi.models import bonds
from cbpd_taichi.specimen import build_specimen

E, NU, RHO = 30e9, 0.25, 2400.0  # [Pa], [-] (bond-based PD: 1/4 in plane strain), [kg/m^3]


@ti.data_oriented
class InverseLengthBondBased(bonds.BondModel):
    """Bond-based PD with c(xi) = 2/3 c_n delta/|xi|; no failure."""

    name = "example_inverse_length"  # the name the solver takes (Simulation(model=...))
    label = "bond-based, 1/r micromodulus"  # its name in tables
    reference = True  # a kernel run with another model's material (bond_based's c_n), not a material.model

    @ti.func
    def failure_energy(self, s, il, q):  # the energy a bond's removal releases / |xi| (unused: no failure)
        return 0.5 * self._c(il) * s * s

    @ti.func
    def _c(self, il):  # the micromodulus of a bond of inverse length il = 1/|xi| [J/m^7]
        return self.c_n * (2.0 / 3.0) * il / self.inv_delta

    @ti.func
    def internal(self, p, fail: ti.template(), src: ti.template(), dt, vh: ti.template()):
        f = ti.Vector([0.0, 0.0], self.real)
        up = src[p]
        for b in range(self.s.ref.row_ptr[p], self.s.ref.row_ptr[p + 1]):
            j, xi, eta, y = bonds.bond(self.s, b, src, up)  # neighbour, bond vector, its change, xi + eta
            il = self.s.ref.ilen[b]
            s, sl = bonds.stretch(xi, eta, y, il)  # stretch s and s / |y|
            f += ti.select(self.s.state.bond[b] != 0, self._c(il) * bonds.weight(self.s, b) * sl, 0.0) * y
        return f, ti.cast(0.0, self.real)  # no bond breaks: nothing dissipated

    @ti.func
    def strain_density(self, p):
        e = ti.cast(0.0, self.real)
        up = self.s.state.u[p]
        for b in range(self.s.ref.row_ptr[p], self.s.ref.row_ptr[p + 1]):
            j, xi, eta, y = bonds.bond(self.s, b, self.s.state.u, up)
            il = self.s.ref.ilen[b]
            s, _ = bonds.stretch(xi, eta, y, il)
            e += ti.select(self.s.state.bond[b] != 0, 0.25 * self._c(il) * s * s * bonds.weight(self.s, b) / il, 0.0)
        return e


def main() -> dict:
    """Register the model, run it (Taichi must be started: ``cb.init``) and return the figures."""
    tiny = os.environ.get("CBPD_EXAMPLE_TINY") == "1"
    side, dx = (0.02, 1e-3) if tiny else (0.04, 0.5e-3)  # a square plate [m], spacing [m]
    models.register(InverseLengthBondBased)  # one line: the solver now takes it by name

    scene = schema.validate(
        {
            "name": "custom_model",
            "geometry": {"shapes": [{"type": "rectangle", "x": [0.0, side], "y": [0.0, side]}]},
            "lattice": {"type": "square", "dx": dx},
            "horizon": {"m": 3},
            # material.model bond_based: c_n calibrated for bond-based PD (12 (lambda + mu) / (pi h delta^3))
            "material": {"model": "bond_based", "E": E, "nu": NU, "rho": RHO, "G_c": 100.0, "thickness": dx},
            "time": {"t_end": 1e-6},
        },
        "custom_model",
    )
    spec = build_specimen(scene)  # positions, volumes, families, loads and the calibrated material
    mat = spec.material
    # the stable step (paper Eq. 47) grows with 1/sqrt(stiffness): c(xi) / c_n is at most
    # 2/3 delta/dx = 2 (the nearest bonds), so a safe step is the bond-based one over sqrt(2)
    dt = 0.8 * mat.stable_dt() / math.sqrt(2.0)
    sim = cb.Simulation(spec, dt, scene=scene, model=InverseLengthBondBased.name)
    ref = cb.Simulation(spec, dt, scene=scene, model="bond_based")
    assert sim.solver.m.name == InverseLengthBondBased.name  # the solver runs our class

    # 1) a homogeneous uniaxial strain: the interior's energy density against the continuum's
    eps = 1e-4
    x = spec.x
    interior = np.all((x > x.min(axis=0) + 2 * mat.delta) & (x < x.max(axis=0) - 2 * mat.delta), axis=1)
    u = np.zeros_like(x)
    u[:, 0] = eps * (x[:, 0] - x[:, 0].mean())
    lam, mu = E * NU / ((1 + NU) * (1 - 2 * NU)), E / (2 * (1 + NU))  # plane strain Lame constants [Pa]
    w_continuum = 0.5 * (lam + 2 * mu) * eps**2  # [J/m^3]
    w = {}
    for name, s in (("inverse_length", sim), ("bond_based", ref)):
        s.solver.set_displacement(u)
        w[name] = float(s.strain_energy_density()[interior].mean())

    # 2) it steps: the plate set expanding at v = 100 (x - x_c) [m/s] keeps kinetic + strain energy
    sim.solver.set_displacement(np.zeros_like(x))  # back to the reference configuration
    sim.solver.set_velocity(100.0 * (x - x.mean(axis=0)))
    e0 = sim.energies()
    n_steps = 100 if tiny else 400
    sim.step(n_steps)
    e1 = sim.energies()
    total0, total1 = e0["kinetic"] + e0["strain"], e1["kinetic"] + e1["strain"]

    print(f"registered models: {', '.join(models.names())}")
    print(
        f"plate {side * 1e3:g} x {side * 1e3:g} mm, dx = {dx * 1e3:g} mm, {spec.n} particles; model {sim.solver.model}"
    )
    print(f"uniaxial strain {eps:g}: interior energy density [J/m^3]")
    print(f"  continuum 1/2 (lambda + 2 mu) eps^2 = {w_continuum:.4f}")
    print(
        f"  1/r micromodulus (this model)       = {w['inverse_length']:.4f} ({w['inverse_length'] / w_continuum:.4f})"
    )
    print(f"  constant micromodulus (bond_based)  = {w['bond_based']:.4f} ({w['bond_based'] / w_continuum:.4f})")
    print(
        f"{n_steps} steps of dt = {dt:.3e} s: kinetic + strain {total0:.6e} J -> {total1:.6e} J "
        f"(relative change {abs(total1 - total0) / total0:.2e}), strain energy now {e1['strain']:.3e} J"
    )
    return {
        "model": sim.solver.model,
        "w": w,
        "w_continuum": w_continuum,
        "total0": total0,
        "total1": total1,
        "strain1": float(e1["strain"]),
    }


if __name__ == "__main__":
    cb.init("cpu", "f64")  # the entry point starts Taichi (importing cbpd_taichi never does)
    main()
