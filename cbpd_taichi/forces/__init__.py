"""Force terms beside the bond model: what else pushes on the particles during a step.

The bond model (``cbpd_taichi.models``) and the scene's loads (``cbpd_taichi.loads``) stay
fused in the solver's force kernel, which is the step's cost. Every other force is a *term*:
one file of this package with its equations in its docstring, and one line in ``TERMS``
below. A step of the solver (``Solver.step``) runs, for each time step::

    model first pass                         (bond-pair sums, failure)
    for term in terms: term.apply(...)       (this package: force densities into ``Solver.fc``)
    force kernel: a = (f_bond + b_load + fc) / rho, velocity-Verlet kick

so a term only writes the force density ``fc`` [N/m^3] of the displacement it is given. The
first term of the list assigns ``fc``, the others add to it; a solver with no term has no
``fc`` at all and its kernels are compiled without it (a run without contact pays nothing).

A term is a class with:

* ``build(solver, spec) -> term | None`` (classmethod): the term for a specimen, or None when
  the scene does not use it;
* ``apply(src, first, book, dt)``: the force density of the displacement field ``src`` [m]
  into ``solver.state.fc`` (``first``: assign instead of add); with ``book`` the energy it
  dissipates over the step of size ``dt`` [s] is booked (``False`` for the initial forces);
* ``begin(dt, t)`` and ``end(dt, t_new, more)``: its own state's first and second half of a
  velocity-Verlet step (a rigid body's kick and drift; ``more``: the next step's first half
  follows at once, as the solver's fused kernels do);
* ``energies() -> dict``: the energies [J] it books, by the name the run's balance knows
  (``ENERGY_KEYS``), ``state() -> dict`` / ``set_state(dict)`` of NumPy arrays for
  checkpoints, ``reset()`` to the state at t = 0, and ``history() -> dict`` of extra
  history columns (``{name: (unit, value)}``).
"""

from __future__ import annotations

from .contact import ParticleContact
from .impactors import Impactors

#: the terms, in the order they act in a step (each adds its force density to ``fc``)
TERMS = (ParticleContact, Impactors)

#: energies [J] that terms book, and how they enter the balance: stored (+) or supplied (-)
#: kinetic + strain + dissipated + contact + friction + impactor_kinetic = external_work
ENERGY_KEYS = ("contact", "friction", "impactor_kinetic")


def build_terms(solver, spec) -> list:
    """The force terms a specimen uses, in ``TERMS`` order."""
    out = []
    for cls in TERMS:
        term = cls.build(solver, spec)
        if term is not None:
            out.append(term)
    return out
