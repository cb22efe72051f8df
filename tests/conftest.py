"""Session setup and the test tiers (tests/README.md).

Every test file belongs to exactly one tier, given here, which marks its tests: ``unit``
(pure functions and helpers, no time stepping), ``physics`` (kernels, calibration, failure,
loads and waves against independent statements), ``scenes`` (specimen-scale runs against
references and the README's figures) and ``cli`` (the command line, run folders,
interruption, sweeps). ``slow`` marks tests of over ~10 s; ``python -m pytest -m "not slow"``
is the quick loop.

``CBPD_TI_DEBUG=1`` starts Taichi with ``debug=True`` instead: every field access is
bounds-checked (an out-of-bounds index raises ``TaichiAssertionError``) and integer
arithmetic is checked for overflow (printed as "... overflow detected"). The debug tier,
tests/test_debug_kernels.py, runs the kernel tests that way in a separate pytest process.

A watchdog bounds every test (setup, call and teardown): after ``CBPD_TEST_WATCHDOG_S`` seconds
(default 1200; 0 turns it off) Python's faulthandler writes every thread's stack and ends the
test's process, so a hang (a deadlock in C code holds the GIL, where no Python-level timeout can
act) is one failed test with its stacks, not a CI run that never ends. pytest-xdist reports the
crashed test and starts a new worker for the rest; the stacks are printed in the summary.
"""

import faulthandler
import os
import shutil
import tempfile
from pathlib import Path

import pytest

DEBUG_ENV = "CBPD_TI_DEBUG"


def taichi_debug() -> bool:
    """True when the session is to run Taichi in debug mode (``CBPD_TI_DEBUG=1``)."""
    return os.environ.get(DEBUG_ENV, "").strip().lower() in ("1", "true", "yes", "on")


TIERS = {
    "unit": (
        "test_analysis.py",
        "test_architecture.py",
        "test_bench.py",
        "test_fem.py",
        "test_frames.py",
        "test_mutate.py",
        "test_render.py",
        "test_tiers.py",
        "test_view.py",
    ),
    "physics": (
        "test_contact.py",
        "test_debug_bounds.py",
        "test_debug_kernels.py",
        "test_discretisation.py",
        "test_failure.py",
        "test_field_layout.py",
        "test_initial.py",
        "test_kernels.py",
        "test_loads.py",
        "test_material.py",
        "test_models.py",
        "test_pair_form.py",
        "test_precision.py",
        "test_precracks.py",
        "test_regions.py",
        "test_waves.py",
    ),
    "scenes": (
        "test_beam_convergence.py",
        "test_glass_convergence.py",
        "test_gpu_ready.py",
        "test_kalthoff_convergence.py",
        "test_scenes.py",
        "test_verification.py",
    ),
    "cli": (
        "test_cli.py",
        "test_cli_set.py",
        "test_crack_clock.py",
        "test_energy_gate.py",
        "test_examples.py",
        "test_first_hour.py",
        "test_input.py",
        "test_interactive.py",
        "test_plots.py",
        "test_report_readings.py",
        "test_robust.py",
        "test_sizing.py",
        "test_sweep.py",
        "test_sweep_resume.py",
    ),
}


def tier_of(filename: str):
    found = [t for t, files in TIERS.items() if filename in files]
    return found[0] if len(found) == 1 else None


# the files with the longest tests first, so that the two worker processes end together: the
# debug tier's pytest subprocess alone takes about 4 min next to the other worker. xdist hands the
# files out in this order only with --no-loadscope-reorder (pyproject.toml's addopts: -n 2 --dist
# loadfile --no-loadscope-reorder); by default it starts with the files of the most tests, and the
# two-test debug files ran last, the suite's tail
FIRST = (
    "test_debug_kernels.py",
    "test_debug_bounds.py",
    "test_scenes.py",
    "test_verification.py",
    "test_precision.py",
    "test_cli.py",
)


def pytest_collection_modifyitems(config, items):
    for item in items:
        tier = tier_of(item.path.name)
        item.add_marker(tier or "untiered")
    rank = {name: k for k, name in enumerate(FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(FIRST)))  # stable: the rest in order


WATCHDOG_ENV = "CBPD_TEST_WATCHDOG_S"
_WATCHDOG_DIR_ENV = "CBPD_TEST_WATCHDOG_DIR"  # shared by the xdist controller and its workers


def watchdog_seconds() -> float:
    raw = os.environ.get(WATCHDOG_ENV, "1200").strip()
    try:
        return float(raw)
    except ValueError:
        raise pytest.UsageError(f"{WATCHDOG_ENV}={raw!r}: give the seconds a test may take, or 0 for none") from None


def pytest_configure(config):
    if not hasattr(config, "workerinput") and _WATCHDOG_DIR_ENV not in os.environ:
        # the controller (or a plain session): the workers it starts inherit the folder, which
        # it removes at its end (pytest_unconfigure)
        os.environ[_WATCHDOG_DIR_ENV] = config._cbpd_watchdog_dir = tempfile.mkdtemp(prefix="cbpd_watchdog_")


def pytest_unconfigure(config):
    folder = getattr(config, "_cbpd_watchdog_dir", None)
    if folder:  # the session that made it, after its summary has printed what was in it
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop(_WATCHDOG_DIR_ENV, None)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    limit = watchdog_seconds()
    folder = os.environ.get(_WATCHDOG_DIR_ENV)
    if limit <= 0 or not folder:
        yield
        return
    path = Path(folder) / f"hung_{os.getpid()}.txt"
    with open(path, "w") as fh:
        fh.write(f"{item.nodeid} had not ended after {limit:g} s ({WATCHDOG_ENV}); its process's stacks:\n")
        fh.flush()
        faulthandler.dump_traceback_later(limit, exit=True, file=fh)
        try:
            yield
        finally:
            faulthandler.cancel_dump_traceback_later()
    path.unlink()


def _hung_before(nodeid: str) -> bool:
    folder = os.environ.get(_WATCHDOG_DIR_ENV)
    if not folder:
        return False
    for p in Path(folder).glob("hung_*.txt"):
        try:  # the other worker's file of its running test: removed when that test ends
            with open(p, errors="replace") as fh:
                if fh.readline().split(" had not ended", 1)[0] == nodeid and fh.read().strip():
                    return True
        except OSError:
            continue
    return False


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    # pytest-xdist (--dist loadfile) gives a crashed worker's unfinished tests, the crashed one
    # included, to its replacement: a test the watchdog ended is failed here, not run again
    if _hung_before(item.nodeid):
        pytest.fail(f"the watchdog ended this test's process earlier in this session ({WATCHDOG_ENV}): not run again")


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    folder = os.environ.get(_WATCHDOG_DIR_ENV)
    if hasattr(config, "workerinput") or not folder or not Path(folder).is_dir():
        return
    for p in sorted(Path(folder).glob("hung_*.txt")):
        terminalreporter.write_sep("=", f"watchdog: {p.name}")
        terminalreporter.write_line(p.read_text(errors="replace"))


def pytest_addoption(parser):
    parser.addoption(
        "--arch",
        default="cpu",
        choices=("cpu", "cuda"),
        help="Taichi back end of the in-process tests (tools/gpu_check.sh runs the physics tier with cuda)",
    )


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu(request):
    """The one place the test suite starts Taichi: CPU backend (``--arch cuda``: CUDA), f64;
    with ``CBPD_TI_DEBUG=1`` in debug mode (bounds and overflow checks, see the module
    docstring). Taichi falls back to the CPU where CUDA does not start: that ends the session."""
    import taichi as ti

    import cbpd_taichi

    arch = request.config.getoption("arch")
    cbpd_taichi.init(arch, "f64", **({"debug": True} if taichi_debug() else {}))
    got = str(ti.lang.impl.current_cfg().arch).split(".")[-1]
    if arch == "cuda" and got != "cuda":
        pytest.exit(f"--arch cuda: Taichi started {got!r}, not CUDA", returncode=3)
    yield
