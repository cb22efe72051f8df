"""Robust runs: divergence, interruption (SIGINT/SIGTERM/SIGKILL), resume, corrupted
checkpoints, reproducibility. Subprocesses, as a user runs them.

Equality measured (CPU, f64): the solver state of a resumed run (every field in the
checkpoint: u, v, acc, A, Sp, bond state, work, diss, ...) and the saved states are
bitwise those of an uninterrupted run, and so are the times, crack and fragment values
and step counts of the summary. The energy *totals* are parallel float reductions
(Taichi's atomic sums), whose order may change from run to run: they are compared to a
relative 1e-12 (two identical uninterrupted runs differ by the same amount).
"""

import hashlib
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

DATA = Path(__file__).parent / "data"
LONG = DATA / "tiny_long.yaml"  # ~3350 steps, ~5 s on 2 cores
EVERY = "500steps"
EXACT = (
    "n_steps",
    "t_end",
    "t_crack_init",
    "crack_speed_max",
    "t_branch",
    "n_fragments",
    "broken_bond_fraction",
    "crack_length_final",
    "n_particles",
    "n_bonds",
    "dt",
    "config_sha256",
)
ENERGY_RTOL = 1e-12


def cmd(*args):
    return [sys.executable, "-m", "cbpd_taichi", *map(str, args)]


def cli(*args):
    return subprocess.run(cmd(*args), capture_output=True, text=True, timeout=300)


def summary(run):
    return json.loads((Path(run) / "summary.json").read_text())


def history_rows(run):
    p = Path(run) / "history.csv"
    return max(0, len(p.read_text().splitlines()) - 2) if p.exists() else 0  # data rows after the initial one


def checkpoint(run):
    with np.load(Path(run) / "checkpoint.npz") as z:
        d = {k: z[k] for k in z.files}
    return d, json.loads(str(d["__meta__"]))


def assert_same_physics(a, b):
    for k in EXACT:
        assert a[k] == b[k], (k, a[k], b[k])
    for k, v in a["energy"].items():
        assert b["energy"][k] == pytest.approx(v, rel=ENERGY_RTOL, abs=0), k
    assert b["energy_balance_error"] == pytest.approx(a["energy_balance_error"], rel=1e-9)


def assert_same_states(ref, run):
    names = sorted(p.name for p in (Path(ref) / "states").glob("*.npz"))
    assert names and names == sorted(p.name for p in (Path(run) / "states").glob("*.npz"))
    for n in names:
        with np.load(Path(ref) / "states" / n) as x, np.load(Path(run) / "states" / n) as y:
            for k in x.files:
                assert np.array_equal(x[k], y[k]), (n, k)


def assert_same_history(ref, run):
    a = np.genfromtxt(Path(ref) / "history.csv", delimiter=",", skip_header=1)
    b = np.genfromtxt(Path(run) / "history.csv", delimiter=",", skip_header=1)
    assert a.shape == b.shape
    exact = [0, 5, 6, 7, 8, 9]  # t, broken bonds, crack tip, length, speed
    assert np.array_equal(a[:, exact], b[:, exact], equal_nan=True)
    np.testing.assert_allclose(b[:, 1:5], a[:, 1:5], rtol=ENERGY_RTOL, atol=0)


def assert_same_final_checkpoint(ref, run):
    """The last periodic checkpoint (step 3000) holds the full f64 state: bitwise equal."""
    a, ma = checkpoint(ref)
    b, mb = checkpoint(run)
    assert ma["step"] == mb["step"] == 3000 and ma["reason"] == mb["reason"] == "periodic"
    for k in ("frame", "rows_written", "n_steps", "t", "tracker"):
        assert ma[k] == mb[k], k
    keys = [k for k in a if k.startswith(("solver.", "tracker."))]
    assert set(keys) == {k for k in b if k.startswith(("solver.", "tracker."))}
    for k in keys:
        assert np.array_equal(a[k], b[k]), k


def start(out, *extra):
    return subprocess.Popen(
        cmd("scene", LONG, "--out", out, "--no-render", "--quiet", "--checkpoint-every", EVERY, *extra),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


HANG = 600  # [s] a guard against a hung subprocess, not a performance bound


def wait_for(pred, proc):
    t0 = time.monotonic()
    while not pred():
        assert proc.poll() is None, "the run ended before it could be interrupted"
        if time.monotonic() - t0 > HANG:
            proc.kill()
            pytest.fail(f"the run made no progress for {HANG} s")
        time.sleep(0.02)


def interrupt(out, sig, rows=10):
    """Start the long scene; once its history has ``rows`` rows, freeze it (SIGSTOP), note its
    history rows, send ``sig`` and let it go on (SIGCONT). (returncode, stderr, data rows when
    the signal was sent, seconds from the signal to the exit (reported, not asserted))."""
    p = start(out)
    wait_for(lambda: history_rows(out) >= rows, p)
    p.send_signal(signal.SIGSTOP)
    rows_at_signal = history_rows(out)
    p.send_signal(sig)
    t = time.monotonic()
    p.send_signal(signal.SIGCONT)
    _, err = p.communicate(timeout=HANG)
    return p.returncode, err, rows_at_signal, time.monotonic() - t


def steps_per_row(s):
    """History interval in steps (tiny_long.yaml: history_every 2 us)."""
    return max(1, int(round(2e-6 / s["dt"])))


def snapshot(folder):
    return {
        str(p.relative_to(folder)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(Path(folder).rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run"
    # its last periodic checkpoint kept, for assert_same_final_checkpoint
    r = cli("scene", LONG, "--out", out, "--no-render", "--quiet", "--checkpoint-every", EVERY, "--keep-checkpoint")
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """A SIGINT-interrupted run of the long scene and a pristine copy of its folder."""
    base = tmp_path_factory.mktemp("sigint")
    out = base / "run"
    rc, err, rows, dt = interrupt(out, signal.SIGINT)
    copy = base / "copy"
    shutil.copytree(out, copy)
    return out, copy, rc, err, rows, dt


# --------------------------------------------------------------------------- divergence


def test_absurd_dt_diverges_with_checkpoint_and_message(tmp_path):
    raw = yaml.safe_load((DATA / "tiny.yaml").read_text())
    del raw["time"]["safety"]  # the schema refuses dt with safety (and safety: null)
    p = tmp_path / "tiny_nosafety.yaml"
    p.write_text(yaml.safe_dump(raw))
    out = tmp_path / "run"
    r = cli(
        "scene",
        p,
        "--set",
        "time.dt=1e-5",
        "--set",
        "time.allow_unstable_dt=true",
        "--out",
        out,
        "--no-render",
        "--quiet",
    )
    assert r.returncode == 3, r.stderr
    s = summary(out)
    assert s["status"] == "diverged"
    assert "stable step" in s["message"] and "nu" in s["message"] and "load" in s["message"]
    assert "diverged" in r.stderr and "stable step" in r.stderr
    assert (out / "checkpoint.npz").is_file() and not (out / "checkpoint.npz.tmp").exists()
    _, meta = checkpoint(out)
    assert meta["reason"] == "diverged"
    # a diverged state is not resumed (it would diverge again)
    r2 = cli("resume", out, "--no-render", "--quiet")
    assert r2.returncode == 2 and "diverged" in r2.stderr


# --------------------------------------------------------------------------- interruption + resume


@pytest.mark.slow
def test_sigint_checkpoints_and_resume_matches_uninterrupted(interrupted, ref):
    out, _, rc, err, rows, dt_exit = interrupted
    assert rc == 130, err
    s = summary(out)
    assert s["status"] == "interrupted" and s["signal"] == "SIGINT"
    # event order, not wall time: the run stops at the first chunk boundary after the signal,
    # so at the latest at the history row after the last one written before it
    assert rows * steps_per_row(s) <= s["n_steps"] <= (rows + 1) * steps_per_row(s) < 3350
    assert f"resume {out}" in err and "python -m cbpd_taichi resume" in s["message"]
    assert (out / "checkpoint.npz").is_file()
    _, meta = checkpoint(out)
    assert meta["reason"] == "interrupted" and meta["step"] == s["n_steps"]
    assert (out / "checkpoint.npz").stat().st_mtime_ns <= (out / "summary.json").stat().st_mtime_ns
    print(f"\nSIGINT: signal -> checkpoint {s['signal_to_checkpoint_s']:.3f} s, signal -> exit {dt_exit:.2f} s")
    r = cli("resume", out, "--no-render", "--quiet", "--keep-checkpoint")
    assert r.returncode == 0, r.stderr
    a, b = summary(ref), summary(out)
    assert b["status"] == "ok" and b["resumed_from"][0]["step"] == s["n_steps"]
    assert_same_physics(a, b)
    assert_same_states(ref, out)
    assert_same_history(ref, out)
    assert_same_final_checkpoint(ref, out)
    r = cli("resume", out, "--no-render", "--quiet")  # nothing left to do
    assert r.returncode == 2 and "complete" in r.stderr


@pytest.mark.slow
def test_sigterm_checkpoints_and_resumes(ref, tmp_path):
    out = tmp_path / "run"
    rc, err, rows, _ = interrupt(out, signal.SIGTERM, rows=25)
    assert rc == 143, err
    s = summary(out)
    assert s["status"] == "interrupted" and s["signal"] == "SIGTERM"
    assert rows * steps_per_row(s) <= s["n_steps"] <= (rows + 1) * steps_per_row(s)
    assert (out / "checkpoint.npz").is_file() and "resume" in err
    r = cli("resume", out, "--no-render", "--quiet")
    assert r.returncode == 0, r.stderr
    assert_same_physics(summary(ref), summary(out))
    assert_same_states(ref, out)


@pytest.mark.slow
def test_sigkill_after_a_periodic_checkpoint_resumes_and_truncates_history(ref, tmp_path):
    """A kill nobody can catch: the periodic checkpoint (500 steps) is the restart point,
    the history rows written after it are cut off and written again."""
    out = tmp_path / "run"
    p = start(out)
    while True:  # freeze the run once its history has rows beyond the last checkpoint, then kill it
        wait_for(lambda: (out / "checkpoint.npz").exists() and history_rows(out) >= 35, p)
        p.send_signal(signal.SIGSTOP)
        _, meta = checkpoint(out)
        rows = history_rows(out) + 1
        if rows > meta["rows_written"]:
            break
        p.send_signal(signal.SIGCONT)
        time.sleep(0.03)
    p.kill()
    p.communicate(timeout=HANG)
    assert meta["reason"] == "periodic" and meta["step"] % 500 == 0
    r = cli("resume", out, "--no-render", "--quiet", "--keep-checkpoint")
    assert r.returncode == 0, r.stderr
    assert_same_physics(summary(ref), summary(out))
    assert_same_history(ref, out)
    assert_same_final_checkpoint(ref, out)


@pytest.mark.slow
def test_truncated_checkpoint_is_refused_and_nothing_changes(interrupted, tmp_path):
    _, copy, *_ = interrupted
    run = tmp_path / "run"
    shutil.copytree(copy, run)
    cp = run / "checkpoint.npz"
    data = cp.read_bytes()
    cp.write_bytes(data[: len(data) // 2])
    before = snapshot(run)
    r = cli("resume", run, "--no-render", "--quiet")
    assert r.returncode == 2, r.stdout + r.stderr
    assert str(cp) in r.stderr and "truncated or corrupted" in r.stderr
    assert snapshot(run) == before
    # a changed value in a well-formed file (valid zip CRCs): the stored SHA-256 catches it
    cp.write_bytes(data)
    with np.load(cp) as z:
        d = {k: z[k] for k in z.files}
    d["solver.u"][5, 1] = np.nextafter(d["solver.u"][5, 1], 1.0)
    with open(cp, "wb") as f:
        np.savez(f, **d)
    before = snapshot(run)
    r = cli("resume", run, "--no-render", "--quiet")
    assert r.returncode == 2 and str(cp) in r.stderr and "checksum" in r.stderr, r.stderr
    assert snapshot(run) == before


@pytest.mark.slow
def test_checkpoint_of_another_config_is_refused(interrupted, tmp_path):
    _, copy, *_ = interrupted
    run = tmp_path / "run"
    shutil.copytree(copy, run)
    cfg = run / "config.yaml"
    sc = yaml.safe_load(cfg.read_text())
    sc["material"]["G_c"] = 6.0
    cfg.write_text(yaml.safe_dump(sc, sort_keys=False))
    before = snapshot(run)
    r = cli("resume", run, "--no-render", "--quiet")
    assert r.returncode == 2 and "another configuration" in r.stderr and "checkpoint.npz" in r.stderr
    assert snapshot(run) == before


# --------------------------------------------------------------------------- reproducibility


@pytest.mark.slow
def test_rerunning_config_yaml_reproduces_the_summary(ref, tmp_path):
    a = summary(ref)
    for k in ("cbpd_taichi", "taichi", "numpy", "python"):
        assert a["versions"][k]
    assert a["arch"] == "cpu" and a["precision"] == "f64" and len(a["config_sha256"]) == 64
    out = tmp_path / "again"
    r = cli("scene", ref / "config.yaml", "--out", out, "--no-render", "--quiet")
    assert r.returncode == 0, r.stderr
    b = summary(out)
    assert_same_physics(a, b)
    assert_same_states(ref, out)
    r = cli("resume", out, "--no-render", "--quiet")  # complete, and no --checkpoint-every: no checkpoint
    assert r.returncode == 2 and "the run is complete" in r.stderr and not (out / "checkpoint.npz").exists()


# --------------------------------------------------------------------------- units (in process)


def test_checkpoint_every_parsing():
    from cbpd_taichi.checkpoint import every_steps, parse_every

    assert parse_every("500steps") == ("steps", 500)
    assert parse_every("1 step") == ("steps", 1)
    assert parse_every("5e-5") == ("time", 5e-5)
    assert parse_every("50 us") == ("time", pytest.approx(5e-5))
    assert every_steps(("time", 5e-5), 1e-7) == 500 and every_steps(("steps", 7), 1e-7) == 7
    for bad in ("0steps", "-1", "soon", "5 GPa"):
        with pytest.raises(ValueError):
            parse_every(bad)
    r = cli("scene", DATA / "tiny.yaml", "--checkpoint-every", "soon")
    assert r.returncode == 2 and "--checkpoint-every" in r.stderr
    h = cli("scene", "--help").stdout
    assert "--checkpoint-every" in h and "500steps" in h and "5e-5" in h


@pytest.mark.slow
def test_solver_state_round_trip_is_bitwise():
    from cbpd_taichi import run, schema
    from cbpd_taichi.solver import Solver

    sc = schema.validate(yaml.safe_load(LONG.read_text()))
    spec, dt, _ = run.prepare(sc)
    a = Solver(spec, dt)
    a.step(300)
    b = Solver(spec, dt)
    b.step(170)
    c = Solver(spec, dt)
    c.set_state(b.get_state())
    c.step(130)
    sa, sc_ = a.get_state(), c.get_state()
    assert sa.keys() == sc_.keys()
    for k in sa:
        assert np.array_equal(sa[k], sc_[k]), k
    # what a checkpoint leaves out: the reference data, which no step writes (300 steps, bonds
    # broken on the way, leave every field of ``ref`` bitwise as uploaded)
    from cbpd_taichi import layout
    from cbpd_taichi.solver import REF_FIELDS

    fresh = Solver(spec, dt)
    assert int(sa["state"].sum()) < int(fresh.get_state()["state"].sum())  # bonds did break
    for k in REF_FIELDS:
        assert np.array_equal(layout.get(getattr(a.ref, k)), layout.get(getattr(fresh.ref, k))), k
    with pytest.raises(ValueError):
        bad = b.get_state()
        bad["u"] = bad["u"][:-1]
        c.set_state(bad)


def test_the_chunk_schedule_depends_on_the_global_step_only():
    from cbpd_taichi.run import Runner, frame_steps

    args = (3350, 17, frame_steps(3350, 1.0, 5), 500, 64)

    def bounds(start):
        out, s = [], start
        while s < args[0]:
            s += Runner.chunk(s, *args)
            out.append(s)
        return out

    full = bounds(0)
    for cut in (17, 500, 612, 1675):
        assert cut in [0] + full
        assert bounds(cut) == [b for b in full if b > cut]
    assert max(np.diff([0] + full)) <= 64
