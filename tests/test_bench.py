"""The benchmark's lattices (timings themselves are never asserted)."""

import numpy as np

from cbpd_taichi import bench
from cbpd_taichi.specimen import build_specimen


def test_square_specimen_is_the_scene_specimen():
    """The stencil-built lattice of ``bench --all`` has the particles, families,
    weights and reverse bonds of the scene pipeline (KD-tree, partial areas)."""
    nx, ny, m = 23, 17, 3.0
    a = bench.square_specimen(nx, ny, m)
    b = build_specimen(bench.beam_scene(nx, ny, m))
    assert np.array_equal(a.x, b.x)
    fa, fb = a.family, b.family
    assert np.array_equal(fa.row_ptr, fb.row_ptr) and np.array_equal(fa.col, fb.col)
    assert np.allclose(fa.beta, fb.beta, rtol=0, atol=1e-12)
    assert np.array_equal(fa.rev, fb.rev)
    assert np.allclose(a.vol, b.vol)


def test_reference_lattice_has_the_issue_bond_count():
    """The lattice of the numba / OpenCL yardstick: 228 x 76, delta = 3 dx, |xi| <= delta."""
    spec = build_specimen(bench.beam_scene(family="le"))
    assert spec.family.n_bonds == bench.REFERENCE_BONDS
