"""Field allocation that is safe on Taichi 1.7's SPIR-V back ends (Vulkan, Metal, OpenGL).

Their struct compiler lays the fields of an SNode tree out in one buffer, sorted by byte size
and packed without alignment padding, and addresses an element of s bytes at
s * floor(offset / s): a field after one whose byte size is not a multiple of 8 starts early and
overlaps it (``tools/repro_vulkan_f64.py``; the O(N) forces in f64 on Vulkan were 11 % off,
bond-based ones 150 x). Every scalar field is therefore allocated with a byte size that is a
multiple of 8 (vector fields of 2 or 4 components already are); the extra elements are never
read. ``put`` and ``get`` keep the NumPy views at the field's own length, so checkpoints and the
public arrays are unchanged. On the CPU, which aligns each field itself, this adds at most 7
unused elements per field.
"""

import numpy as np
import taichi as ti

_BYTES = {ti.u8: 1, ti.i32: 4, ti.f32: 4, ti.f64: 8}


def aligned(n: int, dtype) -> int:
    """Elements to allocate for n elements of ``dtype`` so that the byte size is a multiple of 8."""
    k = 8 // _BYTES[dtype]
    return -(-n // k) * k


def scalar(dtype, n: int):
    """A scalar field of n elements of ``dtype``, allocated with ``aligned(n, dtype)``."""
    f = ti.field(dtype, aligned(n, dtype))
    f.cbpd_len = n  # the length of its NumPy views (``put``, ``get``)
    return f


def length(fld) -> int:
    return getattr(fld, "cbpd_len", fld.shape[0])


def put(fld, a) -> None:
    """``fld.from_numpy(a)`` for a field that may have more elements than ``a`` (zeros after)."""
    a = np.asarray(a)
    m = fld.shape[0]
    if a.shape[0] < m:
        a = np.concatenate([a, np.zeros((m - a.shape[0], *a.shape[1:]), a.dtype)])
    fld.from_numpy(np.ascontiguousarray(a))


def get(fld) -> np.ndarray:
    """``fld.to_numpy()`` cut to the field's own length."""
    return fld.to_numpy()[: length(fld)]
