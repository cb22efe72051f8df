"""State hashes of small runs of every shipped model with bond failure, the bitwise check of
a refactoring of the models (tests/test_models.py compares them with tests/data/model_hashes.json,
which holds one set per kind of CPU: the last bits of the same code's results differ between CPUs).

``python tests/model_hashes.py`` prints the hashes as JSON (Taichi on the CPU, f64). The stored
file was written by this script on the code before the models owned their parameters, fields
and failure energy (commit 5143797, issue 25 item 1); a later change that alters any of these
numbers is a change of the results, not a refactoring.
"""

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from helpers import scene  # noqa: E402

PATCH = [{"type": "rectangle", "x": [0, 0.010], "y": [0, 0.008]}]
STEPS = 200
# (name, model, material overrides)
CASES = (
    ("cbpd_nu0.2_rotation", "cbpd", {"nu": 0.2}),
    ("cbpd_nu0.3_stretch", "cbpd", {"nu": 0.3}),
    ("cbpd_nu0.2_tension_only", "cbpd", {"nu": 0.2, "tension_only": True}),
    ("bond_based", "bond_based", {"model": "bond_based", "nu": 0.25}),
    ("bond_based_tension_only", "bond_based", {"model": "bond_based", "nu": 0.25, "tension_only": True}),
    ("algorithm1", "algorithm1", {"nu": 0.2}),
)


def _sha(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def run_case(model: str, material: dict) -> dict:
    """sha256 of u, v, the bond state, the dissipated energy and the external work after
    ``STEPS`` steps of a patch expanding with a random velocity field (bonds break), and the
    number of broken bonds."""
    from cbpd_taichi.solver import Solver
    from cbpd_taichi.specimen import build_specimen

    over = {f"material__{k}": v for k, v in material.items()}
    spec = build_specimen(scene(geometry__shapes=PATCH, **over))
    dt = 0.5 * spec.material.stable_dt()
    s = Solver(spec, dt, model=model)
    rng = np.random.default_rng(7)
    x = spec.x - spec.x.mean(axis=0)
    rate = 3e-2 / (STEPS * dt)  # a strain of 3 % over the run, beyond the failure strain (~0.2 %)
    v = rate * x * np.array([1.0, 0.6]) + rate * 2e-3 * rng.standard_normal((spec.n, 2))
    s.set_velocity(v)
    s.step(STEPS // 2)
    s.step(STEPS - STEPS // 2)
    return {
        "u": _sha(s.displacements()),
        "v": _sha(s.velocities()),
        "state": _sha(s.state.bond.to_numpy()[: s.n_bonds]),
        "diss": _sha(s.diss.to_numpy()),
        "work": _sha(s.work.to_numpy()),
        "broken": int((~s.bond_state()).sum()),
    }


def cpu_kind() -> str:
    """The machine and whether its CPU has AVX-512 (for the failure message)."""
    import platform

    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        flags = ""
    return f"{platform.machine()}{', AVX-512' if 'avx512f' in flags else ''}"


def all_hashes() -> dict:
    return {name: run_case(model, mat) for name, model, mat in CASES}


if __name__ == "__main__":
    import cbpd_taichi

    cbpd_taichi.init("cpu", "f64")
    print(json.dumps(all_hashes(), indent=1, sort_keys=True))
