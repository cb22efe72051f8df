"""Reproduce Zhou et al. (2017): run the paper's studies (scenes/sweeps/*.yaml) as parallel
sweeps, check the plate with a hole against FEM, and write DIR/report.md with tables, trend
checks and figures (see tools/paper/report.py).

    python tools/reproduce_paper.py [--out DIR] [--workers N] [--quick] [--rerun] [--study NAME]

--quick shrinks everything (coarse lattices, fewer steps) into a smoke test of about a minute on
2 cores; the full reproduction runs the paper's resolutions (tens of minutes on 2 cores).
Existing sweep results in DIR made in the same mode are reused unless --rerun.
"""

from __future__ import annotations

import sys
from pathlib import Path

# run as a script, sys.path[0] is tools/: put the repository root first so that ``tools.paper``
# imports (spawned sweep workers inherit the path)
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tools.paper.report import main  # noqa: E402

if __name__ == "__main__":  # the guard matters: worker processes are spawned and re-import this file
    sys.exit(main())
