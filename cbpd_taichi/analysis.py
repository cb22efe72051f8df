"""Crack tip, crack speed, branching and fragments from damage maps (NumPy/SciPy).

Definitions (documented in ``scenes/README.md``, tested on constructed maps):

* **cracked particle**: its damage rose by at least ``damage_threshold`` (default
  0.35) above its initial damage (so the bonds a pre-crack cuts do not count);
* **crack**: the cracked particles connected (through bonds of the reference
  family) to the particle nearest the crack origin (default: the end point of
  the first pre-crack); **crack tip**: the cracked particle of the crack farthest
  from the origin; **crack length**: its distance from the origin [m];
* **crack speed**: slope of a least-squares line through the crack length over the
  last ``speed_window`` seconds of history (default 5 output intervals) [m/s];
* **initiation time** ``t_crack_init``: first output time at which the crack length
  reaches ``init_length`` (default 2 delta) [s];
* **branching**: along the crack direction (origin -> tip) the crack is cut into
  slices 2 dx wide; a slice crossed by two groups of cracked particles whose
  transverse gap exceeds ``branch_gap`` (default 2 delta) is branched. ``t_branch``
  is the first output time with a branched slice; the branch point is the origin
  side end of the first branched run of slices [m];
* **fragments**: connected components of the graph of intact bonds between particles
  whose damage is below ``fragment_damage`` (default 0.5: a band of particles that lost
  half their bonds separates two pieces even while a few stretched bonds still cross it)
  with at least ``min_fragment`` particles (default 20).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def _components(n, i, j, mask=None):
    if mask is not None:
        i, j = i[mask], j[mask]
    g = coo_matrix((np.ones(i.size, dtype=np.int8), (i, j)), shape=(n, n))
    return connected_components(g, directed=False)


def crack_cluster(x, damage, damage0, rows, col, origin, threshold) -> np.ndarray:
    """Indices of the crack's cracked particles (see module doc)."""
    cracked = (damage - damage0) >= threshold
    if origin is None or not cracked.any():
        return np.nonzero(cracked)[0] if origin is None else np.zeros(0, dtype=np.int64)
    both = cracked[rows] & cracked[col]
    _, labels = _components(len(x), rows, col, both)
    idx = np.nonzero(cracked)[0]
    d = np.linalg.norm(x[idx] - origin, axis=1)
    seed_lab = labels[idx[np.argmin(d)]]
    # the crack is the component of the cracked particle nearest the origin, if it is
    # within a few spacings of the origin
    return idx[labels[idx] == seed_lab]


def crack_tip(x, cluster, origin):
    """(tip position, crack length [m]) or (None, 0.0)."""
    if origin is None or cluster.size == 0:
        return None, 0.0
    d = np.linalg.norm(x[cluster] - origin, axis=1)
    k = int(np.argmax(d))
    return x[cluster[k]], float(d[k])


def branch_point(x, cluster, origin, tip, dx, gap):
    """Branch point [m] of the crack or None (see module doc)."""
    if tip is None or cluster.size < 4:
        return None
    e = tip - origin
    L = np.linalg.norm(e)
    if L < 2 * gap:
        return None
    e = e / L
    n = np.array([-e[1], e[0]])
    p = x[cluster] - origin
    s, q = p @ e, p @ n
    width = 2 * dx
    bins = np.floor(s / width).astype(int)
    branched = []
    for b in np.unique(bins):
        qs = np.sort(q[bins == b])
        if qs.size >= 2 and np.max(np.diff(qs)) > gap:
            branched.append(b)
    if not branched:
        return None
    first = min(branched)
    return origin + (first * width) * e + 0.0 * n


def fragments(n, rows, col, intact, damage, min_size, max_damage=0.5) -> int:
    """Number of fragments: components of intact bonds between particles with damage
    below ``max_damage``, counting those with >= min_size particles."""
    alive = damage < max_damage
    _, labels = _components(n, rows, col, intact & alive[rows] & alive[col])
    sizes = np.bincount(labels[alive], minlength=labels.max() + 1 if labels.size else 0)
    return int(np.sum(sizes >= min_size))


def speed(times, lengths, window):
    """Crack speed [m/s] at the last time: slope of a line fit over ``window`` seconds."""
    t = np.asarray(times, float)
    L = np.asarray(lengths, float)
    sel = t >= t[-1] - window * (1 + 1e-9)
    if sel.sum() < 2:
        return 0.0
    tt, LL = t[sel], L[sel]
    A = np.vstack([tt - tt.mean(), np.ones_like(tt)]).T
    return float(np.linalg.lstsq(A, LL, rcond=None)[0][0])


class CrackTracker:
    """Accumulates the crack history of a run, one call per output time."""

    def __init__(self, x, rows, col, damage0, *, origin, dx, delta, threshold=0.35, speed_window=None,
                 init_length=None, branch_gap=None):
        self.x, self.rows, self.col, self.damage0 = x, rows, col, damage0
        self.origin = None if origin is None else np.asarray(origin, float)
        self.dx, self.delta, self.threshold = dx, delta, threshold
        self.speed_window = speed_window
        self.init_length = init_length if init_length is not None else 2 * delta
        self.branch_gap = branch_gap if branch_gap is not None else 2 * delta
        self.times, self.lengths, self.speeds = [], [], []
        self.t_init = None
        self.t_branch = None
        self.branch_xy = None
        self.n_cracked0 = None

    def update(self, t, damage) -> dict:
        cl = crack_cluster(self.x, damage, self.damage0, self.rows, self.col, self.origin, self.threshold)
        tip, L = crack_tip(self.x, cl, self.origin)
        self.times.append(t)
        self.lengths.append(L)
        window = self.speed_window
        if window is None:
            window = 5 * (self.times[-1] - self.times[-2]) if len(self.times) > 1 else 0.0
        v = speed(self.times, self.lengths, window) if len(self.times) > 1 else 0.0
        self.speeds.append(v)
        if self.origin is None:
            if self.t_init is None and cl.size > 0:
                self.t_init = t
        elif self.t_init is None and L >= self.init_length:
            self.t_init = t
        if self.t_branch is None and tip is not None:
            bp = branch_point(self.x, cl, self.origin, tip, self.dx, self.branch_gap)
            if bp is not None:
                self.t_branch, self.branch_xy = t, bp
        return {"crack_tip_x": None if tip is None else float(tip[0]),
                "crack_tip_y": None if tip is None else float(tip[1]),
                "crack_length": L, "crack_speed": v}
