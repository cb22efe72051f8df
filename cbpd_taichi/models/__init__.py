"""The models: one file per model, each a :class:`~cbpd_taichi.models.bonds.BondModel`
subclass with its equations in the docstring, and this registry (name -> class), which the
solver, the scene schema and the CLI read.

A new model is one new file plus one ``register`` call (tests/test_models.py registers a
bond-based model with a conical micromodulus that lives in the tests only).
"""

from __future__ import annotations

from .algorithm1 import Algorithm1
from .bond_based import BondBased
from .bonds import BondModel
from .cbpd import CBPD

MODELS: dict[str, type[BondModel]] = {}


def register(cls: type[BondModel]) -> type[BondModel]:
    """Add a model class under ``cls.name`` (usable as a class decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, BondModel)) or not cls.name:
        raise TypeError(f"{cls!r}: a model is a BondModel subclass with a non-empty name")
    MODELS[cls.name] = cls
    return cls


def get(name: str) -> type[BondModel]:
    """The model class registered as ``name``; ValueError naming the choices otherwise."""
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"unknown kernel model {name!r}; the models are {', '.join(MODELS)}") from None


def names() -> tuple[str, ...]:
    return tuple(MODELS)


for _cls in (CBPD, BondBased, Algorithm1):
    register(_cls)

__all__ = ["MODELS", "BondModel", "get", "names", "register"]
