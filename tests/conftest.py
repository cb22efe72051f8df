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


def pytest_addoption(parser):
    parser.addoption(
        "--arch",
        default="cpu",
        choices=("cpu", "cuda"),
        help="Taichi back end of the in-process tests (tools/gpu_check.sh runs the physics tier with cuda)",
    )


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu(request):
    """The one place the test suite starts Taichi: CPU backend (``--arch cuda``: CUDA), f64.
    Taichi falls back to the CPU where CUDA does not start: that ends the session."""
    import taichi as ti

    import cbpd_taichi

    arch = request.config.getoption("arch")
    cbpd_taichi.init(arch, "f64")
    got = str(ti.lang.impl.current_cfg().arch).split(".")[-1]
    if arch == "cuda" and got != "cuda":
        pytest.exit(f"--arch cuda: Taichi started {got!r}, not CUDA", returncode=3)
    yield
