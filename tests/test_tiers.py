"""The suite's own rules (tests/README.md): every test file has one tier, the markers are
registered, CI cannot skip what it installs."""

import os
import re
import sys
from pathlib import Path

import conftest
import helpers
import pytest

HERE = Path(__file__).parent
ROOT = HERE.parent


def test_every_test_file_is_in_exactly_one_tier():
    files = sorted(p.name for p in HERE.glob("test_*.py"))
    untiered = [f for f in files if conftest.tier_of(f) is None]
    assert not untiered, f"add these to conftest.TIERS (and tests/README.md): {untiered}"
    listed = [f for names in conftest.TIERS.values() for f in names]
    assert len(listed) == len(set(listed))


def test_markers_are_registered_and_strict():
    text = (ROOT / "pyproject.toml").read_text()
    ini = text[text.index("[tool.pytest.ini_options]") :]
    block = ini[ini.index("markers = [") :]
    names = set(re.findall(r'^\s*"(\w+):', block[: block.index("\n]")], re.M))
    assert {"unit", "physics", "scenes", "cli", "slow"} <= names
    assert set(conftest.TIERS) <= names
    assert re.search(r'^addopts = ".*--strict-markers', ini, re.M)


def test_the_readme_documents_every_tier():
    text = (HERE / "README.md").read_text()
    for tier in (*conftest.TIERS, "slow"):
        assert f"`{tier}`" in text, tier


def test_ci_turns_a_missing_back_end_into_a_failure(monkeypatch):
    monkeypatch.setenv("CI", "true")
    assert helpers.ci_strict()
    with pytest.raises(pytest.fail.Exception, match="CI=true requires it"):
        helpers.require(False, "Vulkan")
    with pytest.raises(pytest.fail.Exception, match="no_such_module"):
        helpers.require_module("no_such_module")
    helpers.require(True, "Vulkan")  # available: nothing happens
    monkeypatch.setenv("CI", "")
    assert not helpers.ci_strict()
    with pytest.raises(pytest.skip.Exception):
        helpers.require(False, "Vulkan")


def test_ci_script_fails_when_apt_get_fails():
    """.ci/run stops when the software Vulkan cannot be installed, and runs the suite with CI=true."""
    import subprocess

    script = (ROOT / ".ci" / "run").read_text()
    assert "CI=" in script and "warning: could not install" not in script
    if sys.platform != "linux":
        pytest.skip("bash script")
    # run its install step with an apt-get that fails: the step must exit non-zero
    fake = HERE / "data" / "failing_apt"
    env = {**os.environ, "PATH": f"{fake}{os.pathsep}{os.environ['PATH']}", "CBPD_CI_INSTALL_ONLY": "1"}
    r = subprocess.run(["bash", str(ROOT / ".ci" / "run")], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode != 0, r.stdout + r.stderr
    assert "apt-get" in r.stderr and "Vulkan" in r.stderr


def test_the_tree_is_ruff_formatted_and_lint_clean():
    """CI keeps the tree as `ruff format` and `ruff check` leave it (ruff is in the test extra)."""
    import shutil
    import subprocess

    ruff = shutil.which("ruff")
    helpers.require(ruff is not None, "ruff (pip install ruff)")
    for args in (["format", "--check", "--quiet"], ["check", "--quiet"]):
        done = subprocess.run([ruff, *args, str(ROOT)], capture_output=True, text=True)
        assert done.returncode == 0, f"ruff {' '.join(args)}:\n{done.stdout}{done.stderr}"


def test_the_watchdog_ends_a_hung_test_with_its_stack_and_runs_the_rest(tmp_path):
    """conftest's watchdog: a test still running after CBPD_TEST_WATCHDOG_S seconds ends its xdist
    worker with every thread's stack in the summary; the replacement worker fails it instead of
    running it again (xdist --dist loadfile hands it back) and runs the rest of its file; the
    session removes its watchdog folder at its end."""
    import subprocess

    (tmp_path / "test_hangs.py").write_text(
        "import time\n\ndef test_hang():\n    time.sleep(120)\n\ndef test_after():\n    pass\n"
    )
    tmp = tmp_path / "tmp"  # the nested session's temporary folders: its watchdog folder goes at its end
    tmp.mkdir()
    env = {
        **os.environ,
        "CBPD_TEST_WATCHDOG_S": "3",
        "PYTHONPATH": os.pathsep.join([str(HERE), str(ROOT)]),
        "TMPDIR": str(tmp),
    }
    env.pop("CBPD_TEST_WATCHDOG_DIR", None)  # a folder of its own, not this session's
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "-c", os.devnull, "--rootdir", str(tmp_path), "-p", "conftest",
         "-n", "1", "--dist", "loadfile", "-q", str(tmp_path / "test_hangs.py")],
        capture_output=True, text=True, env=env, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    out = r.stdout + r.stderr
    assert r.returncode == 1, out
    assert "worker 'gw0' crashed while running" in out and "test_hangs.py::test_hang" in out, out
    assert "had not ended after 3 s" in out and 'test_hangs.py", line 4 in test_hang' in out, out
    assert "not run again" in out and "1 passed" in out, out
    assert not list(tmp.glob("cbpd_watchdog_*")), "the session left its watchdog folder behind"


def test_the_watchdog_check_survives_the_other_worker_removing_its_file(tmp_path, monkeypatch):
    """The other worker's per-test file may go between the folder listing and the read (its test
    ended): that is no hung test, not an error (a dangling link stands for the removed file)."""
    (tmp_path / "hung_1.txt").symlink_to(tmp_path / "gone.txt")
    (tmp_path / "hung_2.txt").write_text("tests/test_x.py::test_y had not ended after 3 s; stacks:\n")  # running
    monkeypatch.setenv("CBPD_TEST_WATCHDOG_DIR", str(tmp_path))
    assert not conftest._hung_before("tests/test_x.py::test_y")
    (tmp_path / "hung_3.txt").write_text("tests/test_x.py::test_y had not ended after 3 s; stacks:\nThread 1\n")
    assert conftest._hung_before("tests/test_x.py::test_y")
