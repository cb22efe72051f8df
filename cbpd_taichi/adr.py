"""Adaptive dynamic relaxation (Kilic & Madenci 2010): quasi-static equilibrium by
fictitiously damped dynamics, for scenes with ``time.solver: adr`` (the plate with a hole).

With the fictitious density lambda_i (a bound on the stiffness row sum, ``_lambda``) and the
local damping coefficient c = 2 sqrt(u.K.u / u.u) from the change of the force (``_damping``),
each fictitious step of size dt is::

    v_{n+1/2} = ((2 - c dt) v_{n-1/2} + 2 dt F_n / lambda) / (2 + c dt),  u_{n+1} = u_n + dt v_{n+1/2}

with the prescribed velocities acting as displacement rates per unit fictitious time [m/s].
With ``hold`` set (the relaxation of ``time.adr_tol`` after the load has reached its final
value, ``cbpd_taichi.run``) the prescribed components stand still at their displacement.
No bond failure. Fields (n,): ``lam`` lambda / dt^2 [N/m^4] (F / lam is a length), ``fcur``,
``fold`` the force densities of this and the last step [N/m^3], ``nd`` the per-particle
numerator and denominator of c.
"""

import math

import taichi as ti

from . import layout
from .models import bonds


@ti.data_oriented
class ADR:
    """ADR on a :class:`~cbpd_taichi.solver.Solver` (its fields, model and loads)."""

    def __init__(self, sv):
        self.sv = sv  # the solver: its fields (self.sv.state.u, self.sv.state.v, ...)
        self.model = sv.m
        self.loads = sv.loads
        n, r = sv.n, sv.real
        self.n, self.real = n, r
        self.lam = layout.scalar(r, n)  # fictitious density per unit volume / dt^2
        self.fcur = ti.Vector.field(2, r, n)
        self.fold = ti.Vector.field(2, r, n)
        self.nd = ti.Vector.field(2, ti.f64, n)
        # set up on the first step (its fictitious masses from the current sums)
        self.ready = False
        self.first = False
        # the prescribed components held at their displacement (velocity 0) instead of moved
        self.hold = False

    def reset(self):
        """Set the fictitious masses up again on the next step (after a reset of the state)."""
        self.ready = False

    @ti.kernel
    def _lambda(self):
        """Fictitious density of adaptive dynamic relaxation (Kilic & Madenci 2010):
        lambda_i / dt^2 = sum_j w_ij (c_n/|xi| + 2|k_t| S0_i/|xi|^2), a bound on the
        row sum of the stiffness (cf. paper Eq. 47; the stretch form's pair term only
        lowers the stiffness, see ``Material.stable_dt``)."""
        for i in range(self.n):
            acc = ti.cast(0.0, self.real)
            for b in range(self.sv.ref.row_ptr[i], self.sv.ref.row_ptr[i + 1]):
                L = (self.sv.ref.X[self.sv.ref.col[b]] - self.sv.ref.X[i]).norm()
                w = bonds.weight(self.sv, b)
                acc += self.model.adr_stiffness(i, b, L, w)
            self.lam[i] = acc

    @ti.kernel
    def _force(self, t: ti.f64):
        for p in range(self.n):
            f, _ = self.model.internal(p, False, self.sv.state.u, 0.0, self.sv.state.v)
            self.fcur[p] = f + self.loads.body_force(p, t, self.sv.state.u)

    @ti.kernel
    def _damping(self, dt: ti.f64):
        """Per particle: numerator u.K.u (local diagonal stiffness from the force change)
        and u.u of the damping coefficient, summed on the host in a fixed order so that
        ADR runs are reproducible bit for bit on a multi-core CPU."""
        for i in range(self.n):
            free = ti.Vector([1.0, 1.0], self.real)
            if self.loads.vgroup[i] >= 0:
                free = 1 - self.loads.vmask[i]
            num = ti.cast(0.0, ti.f64)
            den = ti.cast(0.0, ti.f64)
            for c in ti.static(range(2)):
                vi = self.sv.state.v[i][c]
                if free[c] > 0 and vi != 0:
                    k = -(self.fcur[i][c] - self.fold[i][c]) / (self.lam[i] * dt * vi)
                    num += ti.cast(self.sv.state.u[i][c] * k * self.sv.state.u[i][c], ti.f64)
                den += ti.cast(free[c] * self.sv.state.u[i][c] * self.sv.state.u[i][c], ti.f64)
            self.nd[i] = ti.Vector([num, den])

    @ti.kernel
    def _update(self, dt: ti.f64, c: ti.f64, first: ti.i32, t_half: ti.f64, hold: ti.i32):
        for i in range(self.n):
            F = self.fcur[i]
            lam = self.lam[i]
            vi = ti.Vector([0.0, 0.0], self.real)
            if first:
                vi = 0.5 * F / lam
            else:
                vi = ((2.0 - c * dt) * self.sv.state.v[i] + 2.0 * F / lam) / (2.0 + c * dt)
            g = self.loads.vgroup[i]
            if g >= 0:
                m = self.loads.vmask[i]
                vp = ti.Vector([0.0, 0.0], self.real)
                if not hold:
                    vp = self.loads.vamp[i] * self.loads.factor(g, t_half)
                vi = (1 - m) * vi + m * vp
            self.sv.state.v[i] = vi
            self.sv.state.u[i] += dt * vi
            self.fold[i] = F

    @ti.kernel
    def _residual(self) -> ti.types.vector(2, ti.f64):
        """(sum |F|^2 over free components, sum |F|^2 over constrained ones) [N^2/m^6]."""
        out = ti.Vector([0.0, 0.0], ti.f64)
        for i in range(self.n):
            free = ti.Vector([1.0, 1.0], self.real)
            if self.loads.vgroup[i] >= 0:
                free = 1 - self.loads.vmask[i]
            for c in ti.static(range(2)):
                f2 = ti.cast(self.fcur[i][c] * self.fcur[i][c], ti.f64)
                out[0] += free[c] * f2
                out[1] += (1 - free[c]) * f2
        return out

    def step(self, n: int = 1):
        """``n`` steps of adaptive dynamic relaxation with fictitious step ``dt``
        (quasi-static equilibrium; the prescribed velocities act as displacement
        rates per unit fictitious time). No bond failure."""
        sv = self.sv
        dt = sv.dt
        if not self.ready:
            sv.geometry_pass()
            self._lambda()
            self.sv.state.v.fill(0)
            self.ready = True
            self.first = True
        for _ in range(n):
            sv.geometry_pass()
            self._force(sv.t)
            c = 0.0
            if not self.first:
                self._damping(dt)
                num, den = (float(v) for v in self.nd.to_numpy().sum(axis=0))
                c = 2.0 * math.sqrt(num / den) if den > 0 and num > 0 else 0.0
                c = min(c, 1.9 / dt)
            self._update(dt, c, int(self.first), sv.t + 0.5 * dt, int(self.hold))
            self.first = False
            sv.t += dt
            sv.n_steps += 1
        sv.sums_stale()  # the ADR update moved u after its force pass

    def residual(self) -> dict:
        """Force residual of the current state: norms over free and constrained DOFs [N/m^3]."""
        self.sv.geometry_pass()
        self._force(self.sv.t)
        r = self._residual()
        free, cons = math.sqrt(r[0]), math.sqrt(r[1])
        return {"free": free, "constrained": cons, "relative": free / cons if cons > 0 else float("nan")}
