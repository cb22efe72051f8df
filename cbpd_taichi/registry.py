"""Scene registry: scenes are discovered from ``scenes/<name>.yaml``.

Installed (``pip install .``) the files ship inside the package as
``cbpd_taichi.scenes``; in a source checkout they are read from ``scenes/``.
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml

from . import schema
from .constants import ADR_STEPS
from .schema import SceneFileError


def scenes_dir() -> Path:
    """The folder of registered scenes: in a source checkout (this package next to
    pyproject.toml) its scenes/, so that the code and the scenes come from one tree (a git
    worktree on PYTHONPATH beside an installed copy gets its own); else the installed
    package data."""
    root = Path(__file__).resolve().parent.parent
    if (root / "pyproject.toml").is_file() and any((root / "scenes").glob("*.yaml")):
        return root / "scenes"
    try:
        from importlib.resources import files

        p = Path(str(files("cbpd_taichi.scenes")))
        if p.is_dir() and any(p.glob("*.yaml")):
            return p
    except (ModuleNotFoundError, TypeError):
        pass
    return root / "scenes"


def available() -> dict[str, Path]:
    return {p.stem: p for p in sorted(scenes_dir().glob("*.yaml"))}


def describe() -> list[tuple[str, str]]:
    out = []
    for name, path in available().items():
        try:
            raw = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
            desc = raw.get("description", "") if isinstance(raw, dict) else "(not a YAML mapping)"
        except (yaml.YAMLError, OSError, UnicodeDecodeError):
            desc = "(unreadable: not a UTF-8 YAML file)"
        out.append((name, str(desc).strip().splitlines()[0] if desc else ""))
    return out


def resolve(name_or_path: str) -> Path:
    """The YAML file of a registered scene name or a path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise SceneFileError(
                p,
                "(file)",
                "no such scene file.",
                f"check the path, or give a registered name ({', '.join(available())}).",
            )
        return p
    scenes = available()
    if name_or_path not in scenes:
        import difflib

        close = difflib.get_close_matches(name_or_path, list(scenes), 1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise SceneFileError(
            name_or_path,
            "(scene)",
            "unknown scene name.",
            f"{hint}Choose one of: {', '.join(scenes)} (python -m cbpd_taichi list), or give a path to a YAML file.",
        )
    return scenes[name_or_path]


def _adr_steps_to(path: Path, overrides: list, t_end: float, label) -> int | None:
    """The ADR steps to ``t_end`` [s] at the scene's fictitious step, for an ADR scene whose
    overrides do not set ``time.adr_steps`` (None otherwise, and for a time section the
    validation will refuse)."""
    if any(o.split("=", 1)[0].strip() == "time.adr_steps" for o in overrides):
        return None
    raw = schema.read_raw(path)
    if overrides:
        raw = schema.apply_overrides(raw, overrides, path if label is None else label)
    tm = raw.get("time") if isinstance(raw, dict) else None
    if not isinstance(tm, dict) or tm.get("solver") != "adr":
        return None
    try:
        step = float(tm["t_end"]) / int(tm.get("adr_steps", ADR_STEPS))
        return max(1, math.ceil(float(t_end) / step - 1e-9))
    except (KeyError, TypeError, ValueError, ZeroDivisionError, OverflowError):
        return None


def load(
    name_or_path: str,
    overrides=(),
    label=None,
    *,
    t_end: float | None = None,
    frames: int | None = None,
    frame_every: float | None = None,
) -> tuple[Path, dict]:
    """``(file, validated scene)`` of a registered scene name or a YAML path, with ``overrides``
    (``key.path=value``), then ``t_end`` [s] (replaces ``time.t_end``), ``frames`` (replaces
    ``output.frames`` and drops ``output.frame_every``) or ``frame_every`` [s] (the reverse)
    applied: see :func:`cbpd_taichi.schema.load`.

    For an ADR scene (``time.solver: adr``) ``t_end`` keeps the scene's fictitious step
    (its t_end / ``time.adr_steps``): ``time.adr_steps`` becomes the steps to the new t_end,
    ceil(t_end / step), unless an override sets it. (Replacing t_end alone would shrink the
    step, and ADR then converges far more slowly.)"""
    path = resolve(name_or_path)
    overrides = list(overrides)
    if t_end is not None:
        n_load = _adr_steps_to(path, overrides, t_end, label)
        if n_load is not None:
            overrides.append(f"time.adr_steps={n_load}")
        overrides.append(f"time.t_end={t_end}")
    if frames is None and frame_every is None:
        return path, schema.load(path, overrides, label)
    raw = schema.read_raw(path)
    if overrides:
        raw = schema.apply_overrides(raw, overrides, path if label is None else label)
    out = raw.setdefault("output", {})
    if isinstance(out, dict):  # (anything else is refused by the validation)
        if frames is not None:
            out.pop("frame_every", None)
            out["frames"] = frames
        if frame_every is not None:
            out.pop("frames", None)
            out["frame_every"] = frame_every
    flags = " and ".join(f for f, v in (("--frames", frames), ("--frame-every", frame_every)) if v is not None)
    if label is None:
        label = f"{path} (with {'--set overrides and ' if overrides else ''}{flags})"
    return path, schema.validate(raw, label)
