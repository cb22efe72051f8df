"""Session setup and the test tiers (tests/README.md).

Every test file belongs to exactly one tier, given here, which marks its tests: ``unit``
(pure functions and helpers, no time stepping), ``physics`` (kernels, calibration, failure,
loads and waves against independent statements), ``scenes`` (specimen-scale runs against
references and the README's figures) and ``cli`` (the command line, run folders,
interruption, sweeps). ``slow`` marks tests of over ~10 s; ``python -m pytest -m "not slow"``
is the quick loop.
"""

import pytest

TIERS = {
    "unit": (
        "test_analysis.py",
        "test_architecture.py",
        "test_bench.py",
        "test_fem.py",
        "test_frames.py",
        "test_render.py",
        "test_tiers.py",
        "test_view.py",
    ),
    "physics": (
        "test_discretisation.py",
        "test_failure.py",
        "test_initial.py",
        "test_kernels.py",
        "test_loads.py",
        "test_material.py",
        "test_models.py",
        "test_pair_form.py",
        "test_precision.py",
        "test_waves.py",
    ),
    "scenes": ("test_gpu_ready.py", "test_scenes.py", "test_verification.py"),
    "cli": (
        "test_cli.py",
        "test_cli_set.py",
        "test_energy_gate.py",
        "test_input.py",
        "test_plots.py",
        "test_report_readings.py",
        "test_robust.py",
        "test_sizing.py",
        "test_sweep.py",
    ),
}


def tier_of(filename: str):
    found = [t for t, files in TIERS.items() if filename in files]
    return found[0] if len(found) == 1 else None


def pytest_collection_modifyitems(config, items):
    for item in items:
        tier = tier_of(item.path.name)
        item.add_marker(tier or "untiered")


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu():
    """The one place the test suite starts Taichi: CPU backend, f64."""
    import cbpd_taichi

    cbpd_taichi.init("cpu", "f64")
    yield
