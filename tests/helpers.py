"""Small scene builders shared by the tests (SI units)."""

import copy

BASE = {
    "name": "patch",
    "geometry": {"shapes": [{"type": "rectangle", "x": [0.0, 0.012], "y": [0.0, 0.012]}]},
    "lattice": {"type": "square", "dx": 0.001, "angle": 0.0},
    "horizon": {"m": 3},
    "material": {"E": 30e9, "nu": 0.2, "rho": 2400.0, "G_c": 100.0, "plane": "strain", "thickness": 0.001},
    "boundary": [],
    "time": {"safety": 0.8},
}


def scene(**over):
    s = copy.deepcopy(BASE)
    for path, val in over.items():
        d = s
        keys = path.split("__")
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = val
    return s
