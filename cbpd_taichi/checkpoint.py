"""Checkpoints of a run: the full solver state and the run's own progress, in one file.

``RUN_DIR/checkpoint.npz`` is a NumPy ``.npz`` (uncompressed, no pickles) holding

* ``solver.<name>``: every state field of the :class:`~cbpd_taichi.solver.Solver`
  (``Solver.get_state``: u, v, acc, A, Sp, state, phi, W, work, diss, bext, the ADR
  fields lam/fcur/fold, ...) and its scalars (t, n_steps, dt, the ADR flags);
* ``run.<name>``: the crack tracker's lists and branch point (NumPy arrays);
* ``__meta__``: one JSON string: format version, scene name, ``config_sha256`` of the
  resolved scene, precision, arch, step/frame/history-row counters, the history.csv
  byte length at the checkpoint, the tracker's scalars, the reason it was written;
* ``__sha256__``: SHA-256 over every other entry (name, dtype, shape and bytes, in
  name order), so a truncated or corrupted file is detected and never loaded.

Writing is atomic: ``checkpoint.npz.tmp`` is written, flushed and fsynced, then
renamed over ``checkpoint.npz`` (and the folder is fsynced), so a crash or a kill
during the write leaves the previous checkpoint intact.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from pathlib import Path

import numpy as np

FORMAT_VERSION = 1
NAME = "checkpoint.npz"
_META, _DIGEST = "__meta__", "__sha256__"


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be used (truncated, corrupted, other scene, ...)."""


# --------------------------------------------------------------------------- config identity


def to_plain(o):
    """``o`` with NumPy scalars made Python numbers and tuples made lists, through dicts and
    lists (for YAML and JSON)."""
    if isinstance(o, dict):
        return {k: to_plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [to_plain(v) for v in o]
    if isinstance(o, np.generic):
        return o.item()
    return o


def canonical_config(scene: dict) -> str:
    """The resolved scene as canonical JSON (sorted keys, exact float repr)."""
    return json.dumps(to_plain(scene), sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_sha256(scene: dict) -> str:
    """SHA-256 of the resolved scene (what ``config.yaml`` of the run folder holds)."""
    return hashlib.sha256(canonical_config(scene).encode()).hexdigest()


# --------------------------------------------------------------------------- --checkpoint-every

_STEPS = re.compile(r"^\s*(\d+)\s*steps?\s*$", re.IGNORECASE)


def parse_every(text: str) -> tuple[str, float | int]:
    """``--checkpoint-every`` value: simulated seconds (``5e-5``, ``50us``) -> ("time", s)
    or a step count (``500steps``) -> ("steps", n). Raises ValueError."""
    text = str(text).strip()
    m = _STEPS.match(text)
    if m:
        n = int(m.group(1))
        if n < 1:
            raise ValueError(f"{text!r}: the step count must be >= 1")
        return "steps", n
    from .schema import Context, Num, SceneFileError

    try:
        v = Num("s", gt=0).check(text, "--checkpoint-every", Context("--checkpoint-every"))
    except SceneFileError:
        raise ValueError(
            f"{text!r}: give simulated seconds (e.g. 5e-5 or '50 us') or a step count (e.g. 500steps)"
        ) from None
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{text!r}: must be a positive time")
    return "time", float(v)


def every_steps(every: tuple[str, float | int] | None, dt: float) -> int | None:
    """The checkpoint interval in steps (a function of the scene only)."""
    if every is None:
        return None
    kind, v = every
    if kind == "steps":
        return int(v)
    return max(1, int(round(float(v) / dt)))


# --------------------------------------------------------------------------- write / read


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        if k == _DIGEST:
            continue
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode())
        h.update(b"\0" + a.dtype.str.encode() + b"\0" + repr(a.shape).encode() + b"\0")
        h.update(a.tobytes())
    return h.hexdigest()


def _fsync_dir(path: Path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write(run_dir: Path, arrays: dict[str, np.ndarray], meta: dict) -> Path:
    """Atomically write ``run_dir/checkpoint.npz``; returns its path."""
    run_dir = Path(run_dir)
    final = run_dir / NAME
    tmp = run_dir / (NAME + ".tmp")
    meta = {**meta, "format_version": FORMAT_VERSION}
    data = {k: np.asarray(v) for k, v in arrays.items()}
    data[_META] = np.array(json.dumps(meta, sort_keys=True, allow_nan=True))
    data[_DIGEST] = np.array(_digest(data))
    with open(tmp, "wb") as f:
        np.savez(f, **data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, final)
    _fsync_dir(run_dir)
    return final


def read(path: Path, *, scene: dict | None = None) -> tuple[dict[str, np.ndarray], dict]:
    """(arrays, meta) of a checkpoint after verifying its digest, format version and,
    with ``scene``, its scene name and config hash. Raises CheckpointError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(
            f"{path}: no checkpoint. Fix: a run writes one when interrupted (Ctrl-C, "
            "SIGTERM), when it diverges, or every --checkpoint-every."
        )
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as e:  # truncated zip, bad CRC, not an npz, pickled object ...
        raise CheckpointError(
            f"{path}: the checkpoint is truncated or corrupted and was not loaded ({type(e).__name__}: {e})."
        ) from None
    if _DIGEST not in data or _META not in data:
        raise CheckpointError(f"{path}: not a cbpd_taichi checkpoint (no digest/metadata); it was not loaded.")
    stored = str(data[_DIGEST])
    if _digest(data) != stored:
        raise CheckpointError(f"{path}: checksum mismatch: the checkpoint is corrupted and was not loaded.")
    try:
        meta = json.loads(str(data.pop(_META)))
    except ValueError as e:
        raise CheckpointError(f"{path}: unreadable metadata ({e}); it was not loaded.") from None
    data.pop(_DIGEST)
    ver = meta.get("format_version")
    if ver != FORMAT_VERSION:
        raise CheckpointError(
            f"{path}: checkpoint format version {ver!r}, this cbpd_taichi reads version "
            f"{FORMAT_VERSION}; rerun the scene."
        )
    if scene is not None:
        if meta.get("scene") != scene["name"]:
            raise CheckpointError(
                f"{path}: the checkpoint is of scene {meta.get('scene')!r}, the run folder's "
                f"config.yaml is scene {scene['name']!r}; refusing to load it."
            )
        sha = config_sha256(scene)
        if meta.get("config_sha256") != sha:
            raise CheckpointError(
                f"{path}: the checkpoint was written for another configuration (config_sha256 "
                f"{str(meta.get('config_sha256'))[:12]}..., config.yaml gives {sha[:12]}...); "
                "refusing to load it."
            )
    return data, meta


def split(data: dict[str, np.ndarray], prefix: str) -> dict[str, np.ndarray]:
    """The entries ``prefix.<name>`` of a checkpoint as {name: array}."""
    p = prefix + "."
    return {k[len(p) :]: v for k, v in data.items() if k.startswith(p)}
