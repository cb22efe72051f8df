"""Minimal reproducer: Taichi 1.7's SPIR-V back ends (Vulkan, Metal, OpenGL) overlap fields.

    python tools/repro_vulkan_f64.py            # vulkan (exit 1: fields overlap)
    python tools/repro_vulkan_f64.py cpu        # the same program on the CPU (exit 0)
    python tools/repro_vulkan_f64.py vulkan pad # every field padded to 8 bytes (exit 0)

Standalone (Taichi and NumPy only). What happens: the SPIR-V struct compiler
(taichi/codegen/spirv/snode_struct_compiler.cpp, ``compute_snode_size``) lays the fields of
one SNode tree (here every field allocated before the first kernel) out in one root buffer,
sorted by their byte size, smallest first, each at the end of the previous one with **no
alignment padding**; a load or store of an element of size s then addresses the buffer in
units of s, so an element at byte offset o is accessed at s * floor(o / s). A field whose
offset is not a multiple of its element size therefore starts up to s - 1 bytes early and
overlaps the end of the field before it: writing one changes the other. Taichi's own
``to_numpy``/``from_numpy`` use the same addressing, so each field on its own reads back what
was written; only the overlap shows.

Here: ``flags`` (u8, 5 elements = 5 bytes) at offset 0; ``idx`` (i32, 4 = 16 bytes) at 5,
accessed at 4 (shifted by 1): idx[0] overlaps flags[4]; ``x`` (f64, 4 = 32 bytes) at 21,
accessed at 16 (shifted by 5): x[0] overlaps idx[3]. With ``pad`` each field is allocated
with a multiple of 8 bytes (flags 8 elements), every offset is a multiple of 8 and nothing
overlaps. (Vulkan reports no
out-of-bounds access either way: Taichi's debug mode checks bounds on the CPU and CUDA only.)

The solver of cbpd_taichi had such fields (``breakable`` u8 of n particles, ``state`` u8 of
n_bonds bonds, i32 fields of odd length): on Vulkan f64 writing ``Sp[0]`` overwrote the states
of the last five bonds, and uploading ``brad`` zeroed ``row_ptr[n]``, which took every bond
of the last particle away (O(N) forces 11 % off, bond-based forces 150 x off); in f32 the
offsets happened to shift every 4-byte field by the same byte, which is why removing or
padding ``breakable`` changed the f32 result.
"""

import sys

import numpy as np
import taichi as ti

arch = sys.argv[1] if len(sys.argv) > 1 else "vulkan"
pad = len(sys.argv) > 2 and sys.argv[2] == "pad"
ti.init(arch=getattr(ti, arch), default_fp=ti.f64, log_level="error", offline_cache=False)

SPECS = {"flags": (ti.u8, 1, 5), "idx": (ti.i32, 4, 4), "x": (ti.f64, 8, 4)}  # dtype, bytes, elements
fields = {}
for name, (dt, size, n) in SPECS.items():
    m = -(-n * size // 8) * 8 // size if pad else n  # elements for a multiple of 8 bytes
    fields[name] = ti.field(dt, m)

# the layout rule of the SPIR-V struct compiler (sorted by byte size, packed) and where each
# field's element 0 is then accessed
offset = 0
for name, f in sorted(fields.items(), key=lambda kv: kv[1].shape[0] * SPECS[kv[0]][1]):
    size = SPECS[name][1]
    print(f"{name:5s} {f.shape[0] * size:3d} bytes at offset {offset:3d}, accessed at {size * (offset // size):3d}")
    offset += f.shape[0] * size

init = {"flags": 1, "idx": 2, "x": 3.0}
for f, v in zip(fields.values(), init.values(), strict=True):
    f.fill(v)
overlaps = []
for name, f in fields.items():
    before = {k: g.to_numpy().copy() for k, g in fields.items()}
    f.fill(100)  # 100 = 0x64 as u8/i32, 100.0 = 0x4059000000000000 as f64
    ok = np.all(f.to_numpy() == 100)
    for other, g in fields.items():
        if other != name:
            changed = np.nonzero(g.to_numpy() != before[other])[0]
            if len(changed):
                overlaps.append(name)
                was, now = before[other].tolist(), g.to_numpy().tolist()
                print(f"writing {name} changed {other}{changed.tolist()}: {was} -> {now}")
    f.fill(init[name])
    if not ok:
        print(f"{name} does not read back what was written")
verdict = "fields OVERLAP" if overlaps else "no overlap"
print(f"{ti.lang.impl.current_cfg().arch} {'padded' if pad else 'unpadded'}: {verdict}")
sys.exit(1 if overlaps else 0)
