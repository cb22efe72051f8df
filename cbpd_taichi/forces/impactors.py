"""Rigid impactors: discs and convex polygons that strike the specimen.

An impactor is a rigid body that translates (it does not rotate: the contact is frictionless,
so a disc or a symmetric projectile meeting the specimen head-on has no torque to turn it).
Its state is its reference point ``X`` [m] and velocity ``V`` [m/s]; its shape is a disc of
radius ``R`` about ``X`` or a convex polygon with vertices ``X + p_k``.

It touches particle p as a particle of the specimen would touch the mirror image of p in the
impactor's surface (the particle contact of ``contact.py`` with ``r = 2 d``): with ``d`` the
signed distance from the particle to the surface (negative inside) and ``n`` the outward
normal at the closest surface point, the force density on p [N/m^3] and the potential [J] are
::

    f_p = 2 c_c V_p (d_c/2 - d) n          (d < d_c/2)
    U_p = c_c V_p^2 (d_c/2 - d)^2

with the contact constant ``c_c`` and distance ``d_c`` of the particle contact
(``contact.stiffness``, ``contact.distance``; the defaults when the scene has no
``contact:``). Its stiffness per particle, ``2 c_c V_p``, is two particle contacts', which
the stable time step allows for (``contact.stable_dt``).

The impactor feels the reaction ``F = -sum_p V_p f_p`` (summed in a fixed order, so runs are
bitwise repeatable) and moves by velocity Verlet in step with the particles::

    V(n+1/2) = V(n) + dt/2 F(n)/M,  X(n+1) = X(n) + dt V(n+1/2),  V(n+1) = V(n+1/2) + dt/2 F(n+1)/M

A *prescribed* impactor (``velocity_history``) moves with the given velocity whatever the
force; its work on the specimen is booked as external work, trapezoidally:
``W += -dt/2 (F(n) + F(n+1)) . V(n+1/2)``. A free impactor's kinetic energy
``1/2 M |V|^2`` is an energy of the balance (``impactor_kinetic``), and its initial kinetic
energy is booked as external work at t = 0, as the specimen's initial velocities are. The
balance of a run with impactors reads::

    kinetic + strain + dissipated + contact + friction + impactor_kinetic = external_work

(``contact`` holds the particle contact's and the impactors' potential energies).
"""

import ast
import math

import numpy as np
import taichi as ti

from .contact import contact_constant

#: vertices of a polygon impactor, at most
MAX_VERTICES = 8
#: particles per block of the fixed-order reduction of the reaction force
BLOCK = 256


def polygon_vertices(imp: dict) -> np.ndarray:
    """The vertices [m] of a rectangle or polygon impactor relative to its ``center``,
    counter-clockwise, (k, 2)."""
    if imp["type"] == "rectangle":
        w, h = (float(v) for v in imp["size"])
        p = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    else:
        p = np.asarray(imp["vertices"], float) - np.asarray(imp["center"], float)
    area2 = float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
    return p if area2 > 0 else p[::-1].copy()


def area(imp: dict) -> float:
    """The impactor's area [m^2]."""
    if imp["type"] == "disc":
        return math.pi * float(imp["radius"]) ** 2
    p = polygon_vertices(imp)
    return 0.5 * abs(float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])))


def signed_distance(imp: dict, center, x: np.ndarray) -> np.ndarray:
    """Signed distance [m] from points ``x`` (n, 2) to the impactor's surface with its
    reference point at ``center`` (negative inside); NumPy, the statement the kernel follows."""
    x = np.asarray(x, float) - np.asarray(center, float)
    if imp["type"] == "disc":
        return np.linalg.norm(x, axis=1) - float(imp["radius"])
    p = polygon_vertices(imp)
    a, b = p, np.roll(p, -1, axis=0)
    e = b - a
    nrm = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]
    side = np.einsum("nkd,kd->nk", x[:, None, :] - a[None], nrm)
    t = np.clip(np.einsum("nkd,kd->nk", x[:, None, :] - a[None], e) / np.einsum("kd,kd->k", e, e), 0, 1)
    closest = a[None] + t[..., None] * e[None]
    dist = np.linalg.norm(x[:, None, :] - closest, axis=2).min(axis=1)
    inside = (side <= 0).all(axis=1)
    return np.where(inside, side.max(axis=1), dist)


def extent(imp: dict, center) -> tuple:
    """(xmin, xmax, ymin, ymax) [m] of the impactor with its reference point at ``center``."""
    c = np.asarray(center, float)
    if imp["type"] == "disc":
        r = float(imp["radius"])
        return (c[0] - r, c[0] + r, c[1] - r, c[1] + r)
    p = polygon_vertices(imp) + c
    return (p[:, 0].min(), p[:, 0].max(), p[:, 1].min(), p[:, 1].max())


def overlay(img: np.ndarray, view, imps: list, X: np.ndarray) -> np.ndarray:
    """Draw the impactors (light grey, dark outline) at positions ``X`` (k, 2) [m] into the
    (H, W, 3) uint8 frame ``img`` of the renderer's ``view`` (in place; returns it)."""
    H, W = img.shape[:2]
    for imp, c in zip(imps, np.asarray(X, float), strict=True):
        x0, x1, y0, y1 = extent(imp, c)
        (ca, ra), (cb, rb) = view.to_pixel([[x0, y1], [x1, y0]])
        c0, c1 = max(int(ca) - 2, 0), min(int(cb) + 3, W)
        r0, r1 = max(int(ra) - 2, 0), min(int(rb) + 3, H)
        if c0 >= c1 or r0 >= r1:
            continue  # out of view
        cols, rows = np.meshgrid(np.arange(c0, c1) + 0.5, np.arange(r0, r1) + 0.5)
        wx = view.bounds[0] + (cols - view.ox) / view.scale
        wy = view.bounds[2] + (H - rows - view.oy) / view.scale
        d = signed_distance(imp, c, np.stack([wx.ravel(), wy.ravel()], axis=1)).reshape(wx.shape) * view.scale
        block = img[r0:r1, c0:c1]
        block[d < 0] = (200, 200, 205)
        block[np.abs(d) < 1.0] = (40, 40, 48)
    return img


@ti.data_oriented
class Impactors:
    """The rigid impactors of a solver ``sv`` (``spec.impactors``: the validated scene
    entries, SI units; ``spec.contact_params``: ``(c_c [N/m^7], d_c [m])``).

    Host state (float64): ``X`` (k, 2) reference points [m], ``V`` (k, 2) velocities [m/s],
    ``F`` (k, 2) the contact force on each [N], ``work`` the external work of the
    prescribed ones [J]. Fields: ``pos`` (k,) vec2 the positions the kernel sees [m],
    ``verts`` (k, MAX_VERTICES) vec2, ``nv`` (k,), ``rad`` (k,) the shapes [m];
    ``react`` (k, n) vec2 the per-particle reaction [N]; ``part`` (k, blocks) vec2 f64 and
    ``out`` (k,) vec2 f64 its fixed-order sums [N]; ``upot`` (k, n) f64 potential [J]."""

    @classmethod
    def build(cls, sv, spec):
        imps = getattr(spec, "impactors", None) or []
        if not imps and not getattr(spec, "impactor_slots", 0):
            return None
        return cls(sv, spec, imps)

    def __init__(self, sv, spec, imps):
        self.sv = sv
        self.spec = spec
        # the scene's impactors, then free slots for ``launch`` (events.py): None until launched
        self.imps0 = list(imps)
        self.k = k = len(imps) + int(getattr(spec, "impactor_slots", 0))
        self.n = n = sv.n
        self.real = r = sv.real
        cfg = spec.contact_params
        self.c_c = contact_constant(spec.material, cfg["stiffness"], float(spec.vol.mean()))
        self.d_w = 0.5 * float(cfg["distance"])
        self.pos = ti.Vector.field(2, r, k)
        self.verts = ti.Vector.field(2, r, (k, MAX_VERTICES))
        self.nv = ti.field(ti.i32, k)  # 0: a disc
        self.rad = ti.field(r, k)
        self.react = ti.Vector.field(2, r, (k, n))
        self.upot = ti.field(ti.f64, (k, n))
        self.nblk = (n + BLOCK - 1) // BLOCK
        self.part = ti.Vector.field(2, ti.f64, (k, self.nblk))
        self.out = ti.Vector.field(2, ti.f64, k)
        self.reset()

    def _shapes(self):
        """Upload the shapes of the impactors in use (a free slot: ``nv = -1``, never touches)."""
        rt = np.float64 if self.real == ti.f64 else np.float32
        verts = np.zeros((self.k, MAX_VERTICES, 2))
        nv = np.full(self.k, -1, np.int32)
        rad = np.zeros(self.k)
        for q, imp in enumerate(self.imps):
            if imp is None:
                continue
            if imp["type"] == "disc":
                rad[q] = float(imp["radius"])
                nv[q] = 0
            else:
                p = polygon_vertices(imp)
                verts[q, : len(p)] = p
                nv[q] = len(p)
        self.verts.from_numpy(verts.astype(rt))
        self.nv.from_numpy(nv)
        self.rad.from_numpy(rad.astype(rt))

    def launch(self, imp: dict) -> int:
        """Put a free impactor (validated entry with ``mass`` resolved) into the next free slot
        at its ``center`` with its ``velocity``; its kinetic energy is booked as external work.
        Returns the slot; ValueError when every slot is taken."""
        free_slots = [q for q, i in enumerate(self.imps) if i is None]
        if not free_slots:
            raise ValueError(f"no free impactor slot (this solver has {self.k}); launch fewer impactors")
        q = free_slots[0]
        self.imps[q] = dict(imp)
        self.M[q] = float(imp["mass"])
        self.hist[q] = None
        self.free[q] = True
        self.X[q] = [float(c) for c in imp["center"]]
        self.V[q] = [float(c) for c in (imp.get("velocity") or (0.0, 0.0))]
        self.Vh[q] = self.V[q]
        self.F[q] = 0.0
        self.V0[q] = self.V[q]
        self.work += 0.5 * self.M[q] * float(self.V[q] @ self.V[q])
        self._shapes()
        self._upload()
        return q

    # ------------------------------------------------------------------ state
    def velocity_at(self, q: int, t: float) -> np.ndarray:
        """The prescribed velocity of impactor q at time t [m/s] (piecewise linear in the
        ``velocity_history`` rows [t, vx, vy], constant outside them)."""
        h = self.hist[q]
        return np.array([np.interp(t, h[:, 0], h[:, 1]), np.interp(t, h[:, 0], h[:, 2])])

    def reset(self):
        k, n0 = self.k, len(self.imps0)
        self.imps = self.imps0 + [None] * (k - n0)
        self.M = np.array([float(i.get("mass") or 0.0) for i in self.imps0] + [0.0] * (k - n0))
        self.hist = [
            None if not i.get("velocity_history") else np.asarray(i["velocity_history"], float) for i in self.imps0
        ]
        self.hist += [None] * (k - n0)
        self.free = np.array([h is None for h in self.hist])
        self.X = np.zeros((k, 2))
        self.V = np.zeros((k, 2))
        for q, i in enumerate(self.imps0):
            self.X[q] = [float(c) for c in i["center"]]
            self.V[q] = [float(c) for c in (i.get("velocity") or (0.0, 0.0))]
        for q in range(n0):
            if not self.free[q]:
                self.V[q] = self.velocity_at(q, 0.0)
        self.F = np.zeros((self.k, 2))
        self.Vh = self.V.copy()
        # the free impactors' initial kinetic energy, supplied at t = 0
        self.work = float(np.sum(0.5 * self.M * self.free * (self.V**2).sum(axis=1)))
        self.peak_force = np.zeros(self.k)
        self.contact_t = np.full((self.k, 2), np.nan)  # first and last time of a contact force [s]
        self.V0 = self.V.copy()
        self._shapes()
        self._upload()

    def _upload(self):
        rt = np.float64 if self.real == ti.f64 else np.float32
        self.pos.from_numpy(self.X.astype(rt))

    def state(self) -> dict:
        return {
            "imp_X": self.X.copy(),
            "imp_V": self.V.copy(),
            "imp_F": self.F.copy(),
            "imp_Vh": self.Vh.copy(),
            "imp_work": np.float64(self.work),
            "imp_peak": self.peak_force.copy(),
            "imp_contact_t": self.contact_t.copy(),
            "imp_M": self.M.copy(),
            "imp_V0": self.V0.copy(),
            # launched impactors (events): their entries, to restore the shapes
            "imp_launched": np.array(repr([i if q >= len(self.imps0) else None for q, i in enumerate(self.imps)])),
        }

    def set_state(self, d: dict):
        self.X = np.array(d["imp_X"], float)
        self.V = np.array(d["imp_V"], float)
        self.F = np.array(d["imp_F"], float)
        self.Vh = np.array(d["imp_Vh"], float)
        self.work = float(d["imp_work"])
        self.peak_force = np.array(d["imp_peak"], float)
        self.contact_t = np.array(d["imp_contact_t"], float)
        self.M = np.array(d["imp_M"], float)
        self.V0 = np.array(d["imp_V0"], float)
        launched = ast.literal_eval(str(d["imp_launched"]))
        for q in range(len(self.imps0), self.k):
            self.imps[q] = launched[q]
            if launched[q] is not None:
                self.free[q] = True
                self.hist[q] = None
        self._shapes()
        self._upload()

    # ------------------------------------------------------------------ kernels
    @ti.func
    def _sdf(self, q, x):
        """(signed distance [m], outward unit normal) from x to impactor q's surface."""
        rel = x - self.pos[q]
        d = ti.cast(0.0, self.real)
        nrm = ti.Vector([1.0, 0.0], self.real)
        nv = self.nv[q]
        if nv < 0:  # a free slot
            d = ti.cast(1e30, self.real)
        elif nv == 0:
            r = rel.norm()
            d = r - self.rad[q]
            if r > 0:
                nrm = rel / r
        else:
            best_side = ti.cast(-1e30, self.real)
            side_n = ti.Vector([1.0, 0.0], self.real)
            best_d2 = ti.cast(1e30, self.real)
            best_v = ti.Vector([0.0, 0.0], self.real)
            for e in range(nv):
                a = self.verts[q, e]
                b = self.verts[q, (e + 1) % nv]
                ed = b - a
                en = ti.Vector([ed[1], -ed[0]]) / ed.norm()
                s = (rel - a).dot(en)
                if s > best_side:
                    best_side = s
                    side_n = en
                tt = ti.min(ti.max((rel - a).dot(ed) / ed.norm_sqr(), 0.0), 1.0)
                v = rel - (a + tt * ed)
                if v.norm_sqr() < best_d2:
                    best_d2 = v.norm_sqr()
                    best_v = v
            if best_side <= 0:  # inside: the nearest edge
                d = best_side
                nrm = side_n
            else:
                d = ti.sqrt(best_d2)
                nrm = best_v / ti.max(d, 1e-300)
        return d, nrm

    @ti.kernel
    def _apply(self, src: ti.template(), first: ti.template()):
        sv = self.sv
        dw = ti.cast(self.d_w, self.real)
        cw = ti.cast(2.0 * self.c_c, self.real)
        for p in range(self.n):
            x = sv.ref.X[p] + src[p]
            f = ti.Vector([0.0, 0.0], self.real)
            for q in range(self.k):
                d, nrm = self._sdf(q, x)
                fq = ti.Vector([0.0, 0.0], self.real)
                u = 0.0
                if d < dw:
                    fq = cw * sv.ref.vol[p] * (dw - d) * nrm
                    u = 0.5 * cw * sv.ref.vol[p] * sv.ref.vol[p] * ti.cast((dw - d) ** 2, ti.f64)
                f += fq
                self.react[q, p] = -fq * sv.ref.vol[p]
                self.upot[q, p] = u
            if ti.static(first):
                sv.state.fc[p] = f
            else:
                sv.state.fc[p] += f
        for q, blk in ti.ndrange(self.k, self.nblk):
            s = ti.Vector([0.0, 0.0], ti.f64)
            for p in range(blk * BLOCK, ti.min((blk + 1) * BLOCK, self.n)):
                s += ti.cast(self.react[q, p], ti.f64)
            self.part[q, blk] = s
        ti.loop_config(serialize=True)
        for q in range(self.k):
            s = ti.Vector([0.0, 0.0], ti.f64)
            for blk in range(self.nblk):
                s += self.part[q, blk]
            self.out[q] = s

    def apply(self, src, first: bool, book: bool, dt: float):
        self._apply(src, first)
        F = self.out.to_numpy().astype(np.float64)
        self.F_new = F
        if not book:  # the initial forces: nothing moved yet
            self.F = F

    def begin(self, dt, t):
        """First half of a step from time t: half kick and drift (prescribed: its velocity at
        t + dt/2)."""
        for q in range(self.k):
            if self.imps[q] is None:  # a free slot
                continue
            if self.free[q]:
                self.Vh[q] = self.V[q] + 0.5 * dt * self.F[q] / self.M[q]
            else:
                self.Vh[q] = self.velocity_at(q, t + 0.5 * dt)
        self.X = self.X + dt * self.Vh
        self._upload()

    def end(self, dt, t_new, more):
        """Second half of the step to t_new with the force of ``apply``; with ``more`` the
        next step's first half at once."""
        F = self.F_new
        for q in range(self.k):
            if self.imps[q] is None:
                continue
            if self.free[q]:
                self.V[q] = self.Vh[q] + 0.5 * dt * F[q] / self.M[q]
            else:
                self.work -= 0.5 * dt * float((self.F[q] + F[q]) @ self.Vh[q])
                self.V[q] = self.velocity_at(q, t_new)
        self.F = F
        fn = np.linalg.norm(F, axis=1)
        self.peak_force = np.maximum(self.peak_force, fn)
        touch = fn > 0
        self.contact_t[touch & np.isnan(self.contact_t[:, 0]), 0] = t_new
        self.contact_t[touch, 1] = t_new
        if more:
            self.begin(dt, t_new)

    # ------------------------------------------------------------------ observables
    @ti.kernel
    def _potential(self) -> ti.f64:
        u = 0.0
        for q, p in self.upot:
            u += self.upot[q, p]
        return u

    def energies(self) -> dict:
        """``impactor_kinetic`` of the free impactors [J], their contact ``contact`` [J] (of
        the last force evaluation, which is of the current positions) and ``impactor_work``,
        the external work of the prescribed ones and the free ones' initial kinetic energy [J]."""
        ke = float(np.sum(0.5 * self.M * self.free * (self.V**2).sum(axis=1)))
        return {"impactor_kinetic": ke, "contact": float(self._potential()), "impactor_work": float(self.work)}

    def summary(self) -> dict:
        """``impactors`` of summary.json: per impactor its mass, initial and final velocity,
        the peak contact force, the first and last time it pushed, and for a free impactor
        the coefficient of restitution along its initial velocity (-V . V0 / |V0|^2)."""
        out = []
        for q, imp in enumerate(self.imps):
            if imp is None:
                continue
            v0 = self.V0[q]
            e = None
            if self.free[q] and float(v0 @ v0) > 0:
                e = -float(self.V[q] @ v0) / float(v0 @ v0)
            t0, t1 = self.contact_t[q]
            out.append(
                {
                    "name": imp.get("name") or f"impactor{q}",
                    "type": imp["type"],
                    "prescribed": not bool(self.free[q]),
                    "mass": float(self.M[q]) if self.free[q] else None,
                    "velocity_initial": [float(c) for c in v0],
                    "velocity_final": [float(c) for c in self.V[q]],
                    "position_final": [float(c) for c in self.X[q]],
                    "peak_force": float(self.peak_force[q]),
                    "contact_start": None if np.isnan(t0) else float(t0),
                    "contact_end": None if np.isnan(t1) else float(t1),
                    "restitution": e,
                    "units": {"mass": "kg", "velocity": "m/s", "position": "m", "force": "N", "time": "s"},
                }
            )
        return {"impactors": out}

    def history(self) -> dict:
        """Columns of history.csv: position [m], velocity [m/s], contact force [N] per impactor."""
        h = {}
        for q in range(self.k):
            imp = self.imps[q] if q < len(self.imps0) else None  # a launch slot: its index
            name = (imp or {}).get("name") or f"impactor{q}"
            for c, a in (("x", 0), ("y", 1)):
                h[f"{name}_{c}"] = ("m", float(self.X[q, a]))
            for c, a in (("vx", 0), ("vy", 1)):
                h[f"{name}_{c}"] = ("m/s", float(self.V[q, a]))
            for c, a in (("fx", 0), ("fy", 1)):
                h[f"{name}_{c}"] = ("N", float(self.F[q, a]))
        return h
