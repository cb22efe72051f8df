"""Loads: the time functions, body forces and prescribed velocities of a specimen's load
groups (``Specimen.groups``), as Taichi fields and the ``ti.func``s the solver's kernels call.

Per particle i: ``vgroup`` (n,) i32 its prescribed-velocity group (-1: none), ``vmask``
(n,) vec2 which components are prescribed (0/1), ``vamp`` (n,) vec2 their amplitude [m/s];
``bgroup`` (n,) i32 its body-force group (-1: none), ``bamp`` (n,) vec2 a body-force density
[N/m^3], ``brad`` (n,) a radial (outward) body-force density [N/m^3] about the group's
centre. Per group g: ``gtype`` the time function (``TIME_FUNCTIONS``: 0 constant, 1 ramp to
1 at t1, 2 exp(-t / tau), 3 linear t / t1) and ``gpar`` (t1 [s], tau [s], centre x, y [m]).
"""

import numpy as np
import taichi as ti

from . import layout
from .specimen import TIME_FUNCTIONS, Specimen


@ti.data_oriented
class Loads:
    def __init__(self, spec: Specimen, X, real, spirv: bool):
        """Fields for the specimen's n particles; ``X`` the solver's reference positions
        field [m] (radial body forces point away from a group centre)."""
        n = spec.n
        self.real = real
        self.spirv = spirv  # no f64 exp on SPIR-V back ends (Vulkan, Metal)
        self.X = X
        self.vgroup = layout.scalar(ti.i32, n)
        self.vmask = ti.Vector.field(2, real, n)
        self.vamp = ti.Vector.field(2, real, n)
        self.bgroup = layout.scalar(ti.i32, n)
        self.bamp = ti.Vector.field(2, real, n)
        self.brad = layout.scalar(real, n)
        ng = max(len(spec.groups), 1)
        self.gtype = layout.scalar(ti.i32, ng)
        self.gpar = ti.Vector.field(4, real, ng)  # t1, tau, centre x, centre y

    def upload(self, spec: Specimen):
        """Copy the specimen's load data into the fields."""
        rt = np.float64 if self.real == ti.f64 else np.float32
        layout.put(self.vgroup, spec.vgroup.astype(np.int32))
        self.vmask.from_numpy(spec.vmask.astype(rt))
        self.vamp.from_numpy(spec.vamp.astype(rt))
        layout.put(self.bgroup, spec.bgroup.astype(np.int32))
        self.bamp.from_numpy(spec.bamp.astype(rt))
        layout.put(self.brad, spec.brad.astype(rt))
        if spec.groups:
            layout.put(self.gtype, np.array([TIME_FUNCTIONS[g["type"]] for g in spec.groups], np.int32))
            self.gpar.from_numpy(np.array([[g["t1"], g["tau"], *g["center"]] for g in spec.groups], rt))

    @ti.func
    def factor(self, g, t):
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
            if ti.static(self.spirv and self.real == ti.f64):
                f = ti.cast(ti.exp(ti.cast(a, ti.f32)), self.real)
            else:
                f = ti.exp(a)
        elif ty == 3:
            f = t / p[0]
        return f

    @ti.func
    def body_force(self, i, t, ufield: ti.template()):
        """Body-force density on particle i at time t [N/m^3] (the radial part along the
        current position ``X + ufield`` from the group centre)."""
        b = ti.Vector([0.0, 0.0], self.real)
        g = self.bgroup[i]
        if g >= 0:
            f = self.factor(g, t)
            b = self.bamp[i] * f
            if self.brad[i] != 0:
                c = ti.Vector([self.gpar[g][2], self.gpar[g][3]], self.real)
                d = self.X[i] + ufield[i] - c
                b += self.brad[i] * f * d / ti.max(d.norm(), 1e-30)
        return b
