"""The solver on a GPU code path without a GPU: Taichi's Vulkan back end (SPIR-V, the
code GPUs run through Vulkan) on Mesa's software driver, which CI installs. Skipped
where no Vulkan device exists, except under CI (CI=true), where that is a failure."""

import json
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest
from helpers import require

DATA = Path(__file__).parent / "data"


def cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "cbpd_taichi", *map(str, args)], capture_output=True, text=True, timeout=600
    )


@cache
def vulkan_works() -> bool:
    code = "import taichi as ti; ti.init(arch=ti.vulkan, log_level='error'); print(ti.lang.impl.current_cfg().arch)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    return r.returncode == 0 and "vulkan" in r.stdout


@pytest.fixture
def vulkan():
    require(vulkan_works(), "a Vulkan device", "apt-get install mesa-vulkan-drivers libvulkan1")


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_vulkan_run_matches_the_cpu(tmp_path, vulkan, precision):
    """The whole run (O(N) kernel, failure, loads, diagnostics) on Vulkan: the same fracture
    as on the CPU in the same precision, on the notched plate whose crack runs from the
    notch (tests/data/notched.yaml): the same initiation time and nearly the same bonds
    (measured: the same broken bonds in either precision; in f64 the energy balance agrees to
    15 digits)."""
    out = {}
    for arch in ("vulkan", "cpu"):
        r = cli(
            "scene",
            DATA / "notched.yaml",
            "--arch",
            arch,
            "--precision",
            precision,
            "--no-render",
            "--quiet",
            "--out",
            tmp_path / arch,
        )
        assert r.returncode == 0, r.stderr[-2000:]
        out[arch] = json.loads((tmp_path / arch / "summary.json").read_text())
    gpu, cpu = out["vulkan"], out["cpu"]
    assert gpu["arch"] == "vulkan" and cpu["arch"] == "cpu" and gpu["status"] == "ok"
    assert "vulkan" in gpu["arch_detail"].lower() and gpu["precision"] == cpu["precision"] == precision
    assert cpu["t_crack_init"] is not None and cpu["broken_bond_fraction"] > 0.05
    assert gpu["t_crack_init"] == cpu["t_crack_init"]
    assert abs(gpu["broken_bond_fraction"] - cpu["broken_bond_fraction"]) <= 0.02 * cpu["broken_bond_fraction"]
