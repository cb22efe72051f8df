"""The paper's tooling, next to the simulator but not installed with it (the wheel holds only
``cbpd_taichi``): the scripts ``reproduce_paper.py``, ``verify.py``, ``fem_plate_hole.py``,
``f32_accuracy.py`` and the package :mod:`tools.paper` (the reproduction report and the FEM
reference). Run the scripts from a clone (``python tools/reproduce_paper.py --help``); the tests
import :mod:`tools.paper` with the repository root on the path (``pythonpath`` in pyproject.toml).
"""
