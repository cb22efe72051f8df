"""Short-range contact between particles that are not joined by an intact bond.

The standard peridynamic short-range force (Silling & Askari 2005; Peridigm's short-range
force contact model), written for the 2D lattice. Two particles i, j closer than the contact
distance ``d_c`` and not joined by an intact bond repel along the line between them
(force density on i [N/m^3], ``r = |x_i - x_j|``, ``e = (x_i - x_j) / r``)::

    f_i = c_c (d_c - r) V_j e                            (r < d_c, no intact bond i-j)
    U   = 1/2 c_c V_i V_j (d_c - r)^2                    (its potential energy per pair [J])

The constants, derived for 2D:

* ``d_c`` (``contact.distance``, default ``0.9 dx``): below the lattice's nearest-neighbour
  distance dx, so that no pair of the reference configuration is in contact (a pre-crack's
  faces, dx apart, touch only when pressed 10 % closer than the lattice spacing); Silling &
  Askari's ``min(0.9 |xi|, 1.35 (r_p + r_p'))`` is 0.9 dx for every pair of the lattice.
* ``c_c`` [N/m^7] from the bond constant: one contact adds the share ``alpha``
  (``contact.stiffness``, default 1/8) of a particle's bond stiffness in the stable time
  step (paper Eq. 47), ``c_c V = alpha c_n sum_j V_j / |xi_j|``, with the lattice sum of
  the family (``Material.stencil``). In the continuum, with the particle's own cell (a disc
  of radius dx/sqrt(pi)) left out, ``sum_j V_j/|xi_j| = 2 pi h (delta - dx/sqrt(pi))`` (3 %
  above the square lattice's sum at m = 3), so ``c_c = c_s / delta`` in Silling & Askari's
  form with ``c_s = 2 pi alpha m (m - 1/sqrt(pi)) c_n``: 5.7 x the bond constant at m = 3
  and alpha = 1/8 (their 3D examples take 15 x). The time step accounts for two contacts
  per particle (``stable_dt``): 1/sqrt(1 + 2 alpha) = 0.894 of the bond model's step at the
  default.

Optional Coulomb friction (``contact.mu``): a tangential force density against the
tangential relative velocity ``w = (v_i - v_j) - ((v_i - v_j).e) e``, regularised below
``v_reg`` (``contact.friction_velocity``, default 1e-3 m/s) so that it does not chatter::

    f_t,i = -mu |f_n,i| min(1, |w| / v_reg) w / |w|

Its work is booked as friction dissipation, trapezoidally over each step like the other
forces' work: ``D_i -= dt/2 V_i (f_t,i(n) + f_t,i(n+1)) . v_i(n+1/2)``.

Neighbours come from a cell list built in Taichi (no host loop over particles): cells of
size at least ``d_c + skin`` over the bounding box of the current positions, particles
counted into cells, a prefix sum, and each particle's candidates (the particles of the 3x3
cells around it within ``d_c + skin``, with the CSR index of their bond when they are in its
family) sorted by index. The list is rebuilt when a particle has moved more than half the
skin (``contact.skin``, default 0.3 dx) since the last build. Since the candidates are
sorted and include every pair within ``d_c``, the forces do not depend on when the list was
built: a run is bitwise the same whatever its rebuilds (and across a checkpoint). Pairs
joined by an unbreakable bond (a no-fail zone) are left out; pairs whose bond is intact are
kept and skipped while the bond stands.
"""

import math

import numpy as np
import taichi as ti

#: candidates per particle (contact partners within d_c + skin)
MAX_CANDIDATES = 16
#: particles per block of the block-wise reductions (bounding box, largest displacement)
BLOCK = 256


def bond_sum(material) -> float:
    """``c_n sum_j V_j / |xi_j|`` over an interior particle's family [N/m^4 per m]."""
    st = material.stencil()
    r = np.linalg.norm(st.xi, axis=1)
    w = st.beta * st.area * material.thickness
    return float(material.c_n * np.sum(w / r))


def contact_constant(material, alpha: float, volume: float) -> float:
    """``c_c`` [N/m^7]: one contact adds ``alpha`` of the bond sum of Eq. 47 (module docstring)."""
    return alpha * bond_sum(material) / volume


def stable_dt(material, alpha: float) -> float:
    """The stable step of paper Eq. 47 with two contacts of stiffness ``alpha`` per particle
    (or one impactor contact, which is as stiff as two) [s]."""
    dt0 = material.stable_dt()
    total = 2 * material.rho / dt0**2  # the bond model's sum_j C_ij V_j
    return math.sqrt(2 * material.rho / (total + 2 * alpha * bond_sum(material)))


@ti.data_oriented
class ParticleContact:
    """Particle-particle contact of a solver ``sv`` (fields below; ``cfg``: the specimen's
    resolved ``contact`` settings, lengths [m]).

    Fields: ``cand`` (n, MAX_CANDIDATES) i32 candidate partners, sorted; ``candb`` their bond
    index in the CSR family (-1: no bond, or a broken one); ``ncand`` (n,) i32; ``xb`` (n,)
    vec2 positions at the last build [m]; ``cell_of`` (n,), ``order`` (n,), ``cell_start``
    (cells + 1,) and ``cell_fill`` (cells,) i32 the cell list; ``ff`` (n,) vec2 the friction
    force density of the last step [N/m^3] and ``fdiss`` (n,) f64 friction dissipation [J]
    (with friction only)."""

    @classmethod
    def build(cls, sv, spec):
        cfg = getattr(spec, "contact", None)
        if not cfg:
            return None
        return cls(sv, spec, cfg)

    def __init__(self, sv, spec, cfg):
        self.sv = sv
        self.n = n = sv.n
        self.real = r = sv.real
        self.d_c = float(cfg["distance"])
        self.skin = float(cfg["skin"])
        self.mu = float(cfg.get("mu", 0.0))
        self.v_reg = float(cfg.get("friction_velocity", 1e-3))
        self.alpha = float(cfg["stiffness"])
        self.c_c = contact_constant(spec.material, self.alpha, float(spec.vol.mean()))
        self.friction = self.mu > 0
        K = MAX_CANDIDATES
        self.cand = ti.field(ti.i32, (n, K))
        self.candb = ti.field(ti.i32, (n, K))
        self.ncand = ti.field(ti.i32, n)
        self.xb = ti.Vector.field(2, r, n)
        self.cell_of = ti.field(ti.i32, n)
        self.order = ti.field(ti.i32, n)
        self.cap = max(2 * n, 64)
        self.cell_start = ti.field(ti.i32, self.cap + 1)
        self.cell_fill = ti.field(ti.i32, self.cap)
        self.bb = ti.field(r, 4)
        self.flags = ti.field(ti.i32, 2)  # candidates lost to the cap, -
        self.nblk = (n + BLOCK - 1) // BLOCK
        self.blk4 = ti.Vector.field(4, r, self.nblk)
        self.blk1 = ti.field(r, self.nblk)
        self.gap = ti.field(ti.f64, ())
        nf = n if self.friction else 1
        self.ff = ti.Vector.field(2, r, nf)
        self.fdiss = ti.field(ti.f64, nf)
        self.n_builds = 0
        self.built = False
        self.closest_min = math.inf

    # ------------------------------------------------------------------ cell list
    @ti.kernel
    def _bbox(self, src: ti.template()):
        """The bounding box of the positions: per block of BLOCK particles, then over the blocks
        (no atomics on one address: every thread contending for it costs more than the loop)."""
        big = 1e300 if ti.static(self.real == ti.f64) else 3e38
        for blk in range(self.nblk):
            lo = ti.Vector([big, big], self.real)
            hi = -lo
            for i in range(blk * BLOCK, ti.min((blk + 1) * BLOCK, self.n)):
                x = self.sv.ref.X[i] + src[i]
                lo = ti.min(lo, x)
                hi = ti.max(hi, x)
            self.blk4[blk] = ti.Vector([lo[0], lo[1], hi[0], hi[1]])
        ti.loop_config(serialize=True)
        for _ in range(1):
            acc = ti.Vector([big, big, -big, -big], self.real)
            for blk in range(self.nblk):
                v = self.blk4[blk]
                acc = ti.Vector(
                    [ti.min(acc[0], v[0]), ti.min(acc[1], v[1]), ti.max(acc[2], v[2]), ti.max(acc[3], v[3])]
                )
            for k in ti.static(range(4)):
                self.bb[k] = acc[k]

    @ti.func
    def _cell(self, x, x0: ti.f64, y0: ti.f64, inv_h: ti.f64, nx: ti.i32, ny: ti.i32):
        cx = ti.min(ti.max(ti.cast(ti.floor((x[0] - x0) * inv_h), ti.i32), 0), nx - 1)
        cy = ti.min(ti.max(ti.cast(ti.floor((x[1] - y0) * inv_h), ti.i32), 0), ny - 1)
        return cx, cy

    @ti.kernel
    def _count(self, src: ti.template(), x0: ti.f64, y0: ti.f64, inv_h: ti.f64, nx: ti.i32, ny: ti.i32):
        for c in range(nx * ny):
            self.cell_fill[c] = 0
        for i in range(self.n):
            cx, cy = self._cell(self.sv.ref.X[i] + src[i], x0, y0, inv_h, nx, ny)
            c = cy * nx + cx
            self.cell_of[i] = c
            ti.atomic_add(self.cell_fill[c], 1)

    @ti.kernel
    def _place(self, ncell: ti.i32):
        """Prefix sum of the counts, then the particles into their cells in index order
        (serial: the order within a cell is then the same on every run)."""
        self.cell_start[0] = 0
        ti.loop_config(serialize=True)
        for c in range(ncell):
            self.cell_start[c + 1] = self.cell_start[c] + self.cell_fill[c]
            self.cell_fill[c] = 0
        ti.loop_config(serialize=True)
        for i in range(self.n):
            c = self.cell_of[i]
            self.order[self.cell_start[c] + self.cell_fill[c]] = i
            self.cell_fill[c] += 1

    @ti.kernel
    def _candidates(
        self, src: ti.template(), x0: ti.f64, y0: ti.f64, inv_h: ti.f64, nx: ti.i32, ny: ti.i32, rc: ti.f64
    ):
        sv = self.sv
        self.flags[0] = 0
        for i in range(self.n):
            xi = sv.ref.X[i] + src[i]
            cx, cy = self._cell(xi, x0, y0, inv_h, nx, ny)
            cnt = 0
            for oy in ti.static(range(-1, 2)):
                for ox in ti.static(range(-1, 2)):
                    gx, gy = cx + ox, cy + oy
                    if 0 <= gx < nx and 0 <= gy < ny:
                        c = gy * nx + gx
                        for k in range(self.cell_start[c], self.cell_start[c + 1]):
                            j = self.order[k]
                            d = sv.ref.X[j] + src[j] - xi
                            if j != i and d.norm_sqr() < rc * rc:
                                b = -1
                                keep = 1
                                for q in range(sv.ref.row_ptr[i], sv.ref.row_ptr[i + 1]):
                                    if sv.ref.col[q] == j:
                                        b = q
                                if b >= 0:
                                    st = sv.state.bond[b]
                                    if st == 3:
                                        keep = 0  # unbreakable: never a contact pair
                                    elif (st & 1) == 0:
                                        b = -1  # broken for good: always a contact pair
                                if keep:
                                    if cnt < MAX_CANDIDATES:
                                        # insertion into the list sorted by j
                                        pos = cnt
                                        while pos > 0 and self.cand[i, pos - 1] > j:
                                            self.cand[i, pos] = self.cand[i, pos - 1]
                                            self.candb[i, pos] = self.candb[i, pos - 1]
                                            pos -= 1
                                        self.cand[i, pos] = j
                                        self.candb[i, pos] = b
                                    else:
                                        ti.atomic_add(self.flags[0], 1)
                                    cnt += 1
            self.ncand[i] = ti.min(cnt, MAX_CANDIDATES)
            self.xb[i] = xi

    def rebuild(self, src):
        """Build the cell list and the candidate lists of the positions ``X + src``."""
        self._bbox(src)
        b = self.bb.to_numpy().astype(np.float64)
        rc = self.d_c + self.skin
        h = rc
        ext = (b[2] - b[0], b[3] - b[1])
        if not all(math.isfinite(e) for e in ext):
            raise FloatingPointError("contact: a particle position is not finite (the run diverged)")
        nx, ny = int(ext[0] / h) + 1, int(ext[1] / h) + 1
        while nx * ny > self.cap:  # fragments far apart: coarser cells, same candidates
            h *= 1.5
            nx, ny = int(ext[0] / h) + 1, int(ext[1] / h) + 1
        args = (float(b[0]), float(b[1]), 1.0 / h, nx, ny)
        self._count(src, *args)
        self._place(nx * ny)
        self._candidates(src, *args, rc)
        lost = int(self.flags[0])
        if lost:
            raise RuntimeError(
                f"contact: {lost} contact candidates beyond {MAX_CANDIDATES} per particle "
                f"(particles packed closer than the lattice allows: the run is diverging, or "
                f"contact.skin = {self.skin:g} m is too large; use a skin below 0.5 dx)"
            )
        self.n_builds += 1
        self.built = True

    @ti.kernel
    def _max_moved(self, src: ti.template()) -> ti.f64:
        """The largest squared displacement since the last build [m^2] (block-wise, as ``_bbox``)."""
        for blk in range(self.nblk):
            m = ti.cast(0.0, self.real)
            for i in range(blk * BLOCK, ti.min((blk + 1) * BLOCK, self.n)):
                d = self.sv.ref.X[i] + src[i] - self.xb[i]
                m = ti.max(m, d.norm_sqr())
            self.blk1[blk] = m
        out = 0.0
        ti.loop_config(serialize=True)
        for blk in range(self.nblk):
            out = ti.max(out, ti.cast(self.blk1[blk], ti.f64))
        return out

    def ensure(self, src):
        """Rebuild the lists if a particle moved more than half the skin since the last build."""
        if not self.built or math.sqrt(self._max_moved(src)) > 0.5 * self.skin:
            self.rebuild(src)

    # ------------------------------------------------------------------ forces
    @ti.kernel
    def _force(self, src: ti.template(), first: ti.template(), book: ti.template(), dt: ti.f64):
        sv = self.sv
        dc = ti.cast(self.d_c, self.real)
        cc = ti.cast(self.c_c, self.real)
        for i in range(self.n):
            xi = sv.ref.X[i] + src[i]
            f = ti.Vector([0.0, 0.0], self.real)
            ft = ti.Vector([0.0, 0.0], self.real)
            for k in range(self.ncand[i]):
                j = self.cand[i, k]
                b = self.candb[i, k]
                touch = b < 0
                if not touch:
                    touch = (sv.state.bond[b] & 1) == 0  # the bond is broken: the pair may touch
                if touch:
                    d = xi - (sv.ref.X[j] + src[j])  # from j to i
                    r2 = d.norm_sqr()
                    if r2 < dc * dc:
                        r = ti.sqrt(r2)
                        e = d / ti.max(r, 1e-30 * dc)
                        fn = cc * (dc - r) * sv.ref.vol[j]
                        f += fn * e
                        if ti.static(self.friction):
                            w = sv.state.v[i] - sv.state.v[j]
                            w -= w.dot(e) * e
                            wn = w.norm()
                            if wn > 0:
                                ft -= self.mu * fn * ti.min(1.0, wn / self.v_reg) * w / wn
            if ti.static(self.friction):
                if ti.static(book):
                    self.fdiss[i] -= 0.5 * dt * ti.cast(sv.ref.vol[i] * (self.ff[i] + ft).dot(sv.state.v[i]), ti.f64)
                self.ff[i] = ft
                f += ft
            if ti.static(first):
                sv.state.fc[i] = f
            else:
                sv.state.fc[i] += f

    def apply(self, src, first: bool, book: bool, dt: float):
        self.ensure(src)
        self._force(src, first, book, dt)

    def begin(self, dt, t):
        pass

    def end(self, dt, t_new, more):
        pass

    # ------------------------------------------------------------------ observables
    @ti.kernel
    def _energy(self, src: ti.template()) -> ti.types.vector(3, ti.f64):
        """(potential energy [J], friction dissipation [J], smallest contact distance / d_c)."""
        sv = self.sv
        out = ti.Vector([0.0, 0.0, 0.0], ti.f64)
        self.gap[None] = 1e300
        for i in range(self.n):
            xi = sv.ref.X[i] + src[i]
            for k in range(self.ncand[i]):
                j = self.cand[i, k]
                b = self.candb[i, k]
                touch = b < 0
                if not touch:
                    touch = (sv.state.bond[b] & 1) == 0
                if touch:
                    r = ti.cast((xi - (sv.ref.X[j] + src[j])).norm(), ti.f64)
                    ti.atomic_min(self.gap[None], r / self.d_c)
                    if r < self.d_c:
                        out[0] += 0.25 * self.c_c * sv.ref.vol[i] * sv.ref.vol[j] * (self.d_c - r) ** 2
            if ti.static(self.friction):
                out[1] += self.fdiss[i]
        out[2] = self.gap[None]
        return out

    def measures(self) -> dict:
        """Contact energy [J], friction dissipation [J] and the closest contact pair's distance
        over ``d_c`` [-] (inf: no candidate pair) of the solver's current displacement."""
        self.ensure(self.sv.state.u)
        e = self._energy(self.sv.state.u)
        closest = float(e[2]) if e[2] < 1e299 else math.inf
        self.closest_min = min(self.closest_min, closest)
        return {"contact": float(e[0]), "friction": float(e[1]), "closest": closest}

    def energies(self) -> dict:
        m = self.measures()
        return {"contact": m["contact"], "friction": m["friction"]}

    def history(self) -> dict:
        return {}

    def summary(self) -> dict:
        """``contact`` of summary.json: the constants, the list rebuilds and the closest
        approach of a contact pair seen at the history rows (over d_c; None: none came near)."""
        return {
            "contact": {
                "distance": self.d_c,
                "skin": self.skin,
                "stiffness": self.alpha,
                "c_c": self.c_c,
                "mu": self.mu,
                "list_builds": self.n_builds,
                "closest_over_distance": self.closest_min if math.isfinite(self.closest_min) else None,
                "units": {"distance": "m", "skin": "m", "c_c": "N/m^7"},
            }
        }

    def reset(self):
        self.built = False
        self.closest_min = math.inf
        if self.friction:
            self.ff.fill(0)
            self.fdiss.fill(0)

    def state(self) -> dict:
        if not self.friction:
            return {}
        return {"contact_ff": self.ff.to_numpy(), "contact_fdiss": self.fdiss.to_numpy()}

    def set_state(self, d: dict):
        self.built = False
        if self.friction:
            self.ff.from_numpy(np.asarray(d["contact_ff"]))
            self.fdiss.from_numpy(np.asarray(d["contact_fdiss"]))
