"""Zhou et al. (2017) reproduction tooling: :mod:`tools.paper.report` (the paper's studies as
sweeps, trend checks, figures, ``report.md``) and :mod:`tools.paper.fem` (the scikit-fem
reference for the plate with a hole). Optional dependencies: ``pip install '.[report]'``
(matplotlib, scikit-fem) or ``'.[fem]'`` (scikit-fem only). SI units throughout.
"""
