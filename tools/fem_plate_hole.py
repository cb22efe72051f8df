"""FEM reference displacements along the central axes of the plate with a hole (paper Sec. 4, Fig. 8).

Solves the linear elastic problem with scikit-fem (tools/paper/fem.py) and writes the two axis profiles
side by side to a CSV file: the horizontal axis y = 25 mm (x, u_x, u_y) and the vertical axis
x = 25 mm (y, u_x, u_y), in metres; nan inside the hole.

    python tools/fem_plate_hole.py --h 0.001 --order 2 --out fem_plate_hole.csv
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the repository root, for tools.paper

from tools.paper.fem import axis_profiles, solve_plate_hole  # noqa: E402

COLUMNS = ["x_m", "ux_horizontal_m", "uy_horizontal_m", "y_m", "ux_vertical_m", "uy_vertical_m"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, default=0.001, help="target element size on the outer boundary [m]")
    ap.add_argument("--order", type=int, choices=(1, 2), default=2, help="Lagrange element degree")
    ap.add_argument("--plane", choices=("strain", "stress"), default="strain")
    ap.add_argument("--n", type=int, default=201, help="points per axis")
    ap.add_argument("--out", default="fem_plate_hole.csv", help="CSV file to write")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    sol = solve_plate_hole(h=args.h, order=args.order, plane=args.plane)
    t1 = time.perf_counter()
    prof = axis_profiles(sol, n=args.n)
    hz, vt = prof["horizontal"], prof["vertical"]
    table = np.column_stack([hz["x"], hz["ux"], hz["uy"], vt["y"], vt["ux"], vt["uy"]])
    header = (
        f"# FEM reference (scikit-fem), plate with a hole, P{args.order}, plane {args.plane}, "
        f"h_max={sol.h:.6g} m, n_dofs={sol.n_dofs}; horizontal axis y=0.025 m, vertical axis x=0.025 m; "
        "SI units, nan inside the hole\n" + ",".join(COLUMNS)
    )
    np.savetxt(args.out, table, delimiter=",", header=header, comments="", fmt="%.10e")
    print(f"n_dofs = {sol.n_dofs}")
    print(f"h = {sol.h:.6g} m (largest edge; target {args.h:g} m)")
    print(f"solve time = {t1 - t0:.2f} s")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
