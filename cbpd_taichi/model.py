"""The old name of :mod:`cbpd_taichi.specimen` (scene -> specimen), kept while solver.py and
simulation.py still import it (issue 13); new code imports :mod:`cbpd_taichi.specimen`."""

from .specimen import (  # noqa: F401
    BC_TYPES,
    TIME_FUNCTIONS,
    SceneError,
    Specimen,
    build_specimen,
    make_geometry,
    make_shape,
    time_factor,
)
