"""Events: time-stamped actions on a running simulation (``events:`` of a scene).

What the interactive window does to a specimen (cbpd_taichi/view.py) is recorded as events,
and a headless run (``python -m cbpd_taichi scene``) applies the same events at the same step,
so a saved session reproduces the window's state bitwise. Every event happens between two
time steps, at ``step`` (the number of steps taken; or the first step at or after ``t`` [s]
when only ``t`` is given), in the order listed:

* ``cut {from, to}`` [m]: the scalpel. Every intact, breakable bond whose *current* segment
  ``x_i - x_j`` meets the segment from-to (closed: an end on the line counts; the rule of
  ``lattice.segments_cross``) breaks now. The strain energy that goes with the bonds,
  ``sum_i V_i (W_i before - W_i after)`` [J], is booked as dissipated, so the balance stays
  closed.
* ``kick {center, radius, velocity}`` [m, m, m/s]: the hammer. The particles whose current
  position lies within ``radius`` of ``center`` gain ``velocity``; the kinetic energy they gain,
  ``sum 1/2 rho V (|v + dv|^2 - |v|^2)`` [J], is booked as external work.
* ``set {key: boundary.K.value, value}``: a load from now on: the value [m/s, Pa] of
  boundary condition K (velocity, traction or pressure) replaced by ``value``; its time
  function stays.
* ``launch {impactor}``: a free rigid impactor (the schema of ``impactors:``) enters at its
  ``center`` with its ``velocity``; its kinetic energy is booked as external work. It must not
  overlap a particle.
* ``pin {region, kind: fixed | no_fail}``: the particles of a region (current positions) are held
  at rest from now on (``fixed``: a zero prescribed velocity, whose work is booked as for any
  velocity condition) or their intact bonds become unbreakable (``no_fail``).

``Events`` keeps the scene's list, tells a stepping loop where to stop (``next_step``) and
applies what is due (``apply_due``); :func:`apply` applies one event to a solver and returns
what it did (``{"type": ..., "bonds": n, "work": J, ...}``).
"""

from __future__ import annotations

import math

import numpy as np

from . import lattice as lat
from .specimen import SceneError, make_shape

EVENT_TYPES = ("cut", "kick", "set", "launch", "pin")


class EventError(SceneError):
    """An event that cannot be applied (names the event's key)."""


def resolve(events: list, dt: float) -> list[dict]:
    """The events with ``step`` set (from ``t`` where only ``t`` is given: the first step at or
    after it), in the order they happen (by step, then as listed)."""
    out = []
    for k, ev in enumerate(events or []):
        e = dict(ev)
        if e.get("step") is None:
            e["step"] = max(0, int(math.ceil(float(e["t"]) / dt - 1e-9)))
        e["step"] = int(e["step"])
        e["_key"] = f"events[{k}]"
        out.append(e)
    return sorted(out, key=lambda e: e["step"])  # stable: the listed order within a step


class Events:
    """The scene's events on a solver: ``next_step(step)`` the step of the next one due after
    ``step`` taken (None: none left), ``apply_due(step)`` applies those at ``step``."""

    def __init__(self, solver, scene: dict):
        self.solver = solver
        self.scene = scene
        self.todo = resolve(scene.get("events") or [], solver.dt)
        self.done: list[dict] = []
        # the current values of the loads that set events change (history.csv shows them)
        bcs = scene.get("boundary") or []
        keys = sorted({e["key"] for e in self.todo if e["type"] == "set"})
        self.values = {key: bcs[int(key.split(".")[1])]["value"] for key in keys}
        self.units = {key: "m/s" if bcs[int(key.split(".")[1])]["type"] == "velocity" else "Pa" for key in keys}

    def history(self) -> dict:
        """History columns: the current value of each load a ``set`` event changes [m/s, Pa]."""
        h = {}
        for key, v in self.values.items():
            if isinstance(v, (list, tuple)):
                h[f"{key}_x"] = (self.units[key], float(v[0]))
                h[f"{key}_y"] = (self.units[key], float(v[1]))
            else:
                h[key] = (self.units[key], float(v))
        return h

    def next_step(self, step: int) -> int | None:
        for e in self.todo:
            if e["step"] >= step:
                return e["step"]
        return None

    def apply_due(self, step: int) -> list[dict]:
        """Apply the events due at ``step`` (and any left behind before it); return what each did."""
        did = []
        while self.todo and self.todo[0]["step"] <= step:
            e = self.todo.pop(0)
            did.append(apply(self.solver, self.scene, e))
            if e["type"] == "set":
                self.values[e["key"]] = e["value"]
            self.done.append(e)
        return did

    def skip_to(self, step: int):
        """Forget the events up to ``step`` (a resumed run: the checkpoint, written after the
        events of its step, holds their effect; the loads they set are set again)."""
        while self.todo and self.todo[0]["step"] <= step:
            e = self.todo.pop(0)
            if e["type"] == "set":  # the loads themselves are in the checkpoint (Solver.get_state)
                self.values[e["key"]] = e["value"]
            self.done.append(e)


# --------------------------------------------------------------------------- the actions


def apply(solver, scene: dict, ev: dict) -> dict:
    """Apply one event to ``solver`` (between steps); returns what it did."""
    t = ev["type"]
    key = ev.get("_key", "event")
    if t == "cut":
        return {"type": t, **cut(solver, ev["from"], ev["to"])}
    if t == "kick":
        return {"type": t, **kick(solver, ev["center"], ev["radius"], ev["velocity"])}
    if t == "set":
        return {"type": t, **set_load(solver, scene, ev["key"], ev["value"], key)}
    if t == "launch":
        return {"type": t, **launch(solver, ev["impactor"], key)}
    if t == "pin":
        return {"type": t, **pin(solver, ev["region"], ev.get("kind", "fixed"), key)}
    raise EventError(f"{key}.type: unknown event {t!r}; use one of {EVENT_TYPES}", f"{key}.type")


def cut_mask(x: np.ndarray, fam, p0, p1, state: np.ndarray) -> np.ndarray:
    """The directed bonds an event ``cut`` breaks: intact and breakable (state 1) and whose
    segment between the current positions ``x`` (n, 2) [m] meets the segment p0-p1."""
    return (state == 1) & lat.crack_cut_mask(x, fam, [(tuple(p0), tuple(p1))])


def _strain_by_particle(solver) -> np.ndarray:
    solver.sums_stale()
    return solver.strain_energy_density().astype(np.float64) * solver.spec.vol


def cut(solver, p0, p1) -> dict:
    """Break the bonds across the segment p0-p1 [m] now; book their energy as dissipated."""
    from . import layout

    state = layout.get(solver.state.bond)[: solver.n_bonds].copy()
    mask = cut_mask(solver.positions(), solver.spec.family, p0, p1, state)
    if not mask.any():
        return {"bonds": 0, "dissipated": 0.0}
    before = _strain_by_particle(solver)
    state[mask] = 0
    layout.put(solver.state.bond, state)
    after = _strain_by_particle(solver)
    diss = solver.state.diss.to_numpy()
    solver.state.diss.from_numpy(diss + (before - after))
    return {"bonds": int(mask.sum()) // 2, "dissipated": float((before - after).sum())}


def kick_mask(solver, center, radius) -> np.ndarray:
    """The particles within ``radius`` [m] of ``center`` [m] (current positions; closed)."""
    d = solver.positions() - np.asarray(center, float)
    return np.einsum("ij,ij->i", d, d) <= float(radius) ** 2


def kick(solver, center, radius, velocity) -> dict:
    """Add ``velocity`` [m/s] to the particles within ``radius`` of ``center``; the kinetic
    energy they gain is booked as external work (on those particles)."""
    sel = kick_mask(solver, center, radius)
    v = solver.state.v.to_numpy()
    dv = np.asarray(velocity, float)
    old = v.astype(np.float64)
    new = old.copy()
    new[sel] += dv
    vol = solver.spec.vol
    gain = 0.5 * solver.rho * vol * (np.einsum("ij,ij->i", new, new) - np.einsum("ij,ij->i", old, old))
    solver.state.v.from_numpy(new.astype(v.dtype))
    work = solver.state.work.to_numpy()
    solver.state.work.from_numpy(work + np.where(sel, gain, 0.0))
    return {"particles": int(sel.sum()), "work": float(gain[sel].sum())}


def set_load(solver, scene: dict, key: str, value, ev_key: str = "event") -> dict:
    """Replace the value of boundary condition K (``key = boundary.K.value``) from now on."""
    parts = str(key).split(".")
    bcs = scene.get("boundary") or []
    if len(parts) != 3 or parts[0] != "boundary" or parts[2] != "value" or not parts[1].isdigit():
        raise EventError(
            f"{ev_key}.key: {key!r} is not a load value; write boundary.K.value (K the condition's index)",
            f"{ev_key}.key",
        )
    k = int(parts[1])
    if k >= len(bcs):
        raise EventError(f"{ev_key}.key: no boundary condition {k} (the scene has {len(bcs)})", f"{ev_key}.key")
    bc = bcs[k]
    spec = solver.spec
    groups = [g for g, grp in enumerate(spec.groups) if grp.get("bc") == k]
    if bc["type"] not in ("velocity", "traction", "pressure") or not groups:
        raise EventError(
            f"{ev_key}.key: boundary condition {k} is {bc['type']!r}, which has no value to set", f"{ev_key}.key"
        )
    g = groups[0]
    if bc["type"] == "velocity":
        sel = spec.vgroup == g
        v = np.asarray(value, float)
        vec = v if v.ndim else np.array([float(v), float(v)])
        spec.vamp[sel] = vec * spec.vmask[sel]
    elif bc["type"] == "traction":
        sel = spec.bgroup == g
        spec.bamp[sel] = np.asarray(value, float) / spec.groups[g]["layer"]
    else:
        sel = spec.bgroup == g
        spec.brad[sel] = float(value) / spec.groups[g]["layer"]
    solver.loads.upload(spec)
    return {"particles": int(sel.sum()), "boundary": k, "value": value}


def launch(solver, imp: dict, ev_key: str = "event") -> dict:
    """A free rigid impactor enters (``impactors:`` entry); its kinetic energy is external work."""
    from .forces.impactors import Impactors, area, signed_distance

    term = next((t for t in solver.terms if isinstance(t, Impactors)), None)
    if term is None:
        raise EventError(f"{ev_key}: this solver has no impactor slot", ev_key)
    imp = dict(imp)
    if "mass" not in imp:
        if "density" not in imp:
            raise EventError(f"{ev_key}.impactor.mass: give mass (kg) or density (kg/m^3)", f"{ev_key}.impactor.mass")
        imp["mass"] = float(imp["density"]) * area(imp) * float(imp.get("thickness", solver.spec.material.thickness))
    gap = signed_distance(imp, imp["center"], solver.positions())
    if gap.min() < term.d_w:
        raise EventError(
            f"{ev_key}.impactor.center: the impactor would overlap the specimen "
            f"({gap.min():.3g} m from a particle, closer than {term.d_w:.3g} m); start it further away",
            f"{ev_key}.impactor.center",
        )
    try:
        q = term.launch(imp)
    except ValueError as e:
        raise EventError(f"{ev_key}: {e}", ev_key) from None
    return {
        "slot": q,
        "work": 0.5 * imp["mass"] * float(np.dot(imp.get("velocity") or (0, 0), imp.get("velocity") or (0, 0))),
    }


def pin_mask(solver, region: dict) -> np.ndarray:
    """The particles of a region (its boundary included) at their current positions."""
    return make_shape(region, "region", inclusive=True).contains(solver.positions())


def pin(solver, region: dict, kind: str = "fixed", ev_key: str = "event") -> dict:
    """Hold the particles of ``region`` at rest from now on (``fixed``), or make their intact
    bonds unbreakable (``no_fail``)."""
    from . import layout

    sel = pin_mask(solver, region)
    spec = solver.spec
    if kind == "no_fail":
        fam = spec.family
        state = layout.get(solver.state.bond)[: solver.n_bonds].copy()
        ends = sel[fam.rows()] | sel[fam.col]
        change = ends & (state == 1)
        state[change] = 3
        layout.put(solver.state.bond, state)
        spec.nofail |= sel
        return {"particles": int(sel.sum()), "bonds": int(change.sum()) // 2}
    g = spec.pin_group
    if g < 0:
        raise EventError(f"{ev_key}: this solver has no pin group (the scene has no pin event)", ev_key)
    take = sel & (spec.vgroup < 0)  # a particle with a velocity condition keeps it
    spec.vgroup[take] = g
    spec.vmask[take] = 1.0
    spec.vamp[take] = 0.0
    solver.loads.upload(spec)
    return {"particles": int(take.sum())}
