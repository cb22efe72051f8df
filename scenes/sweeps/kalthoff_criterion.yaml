# Kalthoff-Winkler under two other failure criteria (issue 24, item 8: whether the criterion
#   removes the branching and the crack from the far edge of the pushed-strip runs), the companion
#   of scenes/sweeps/kalthoff_convergence.yaml; tools/kalthoff_convergence.py runs the three
#   sweeps and writes docs/verification/kalthoff_convergence.md.
# Base scene scenes/kalthoff_winkler.yaml at dx = 1 mm, m = 3 (the study's run m3_dx1, the scene
#   default: tension-only failure, the corrected critical energy w_c of G_c).
# Runs: the paper's printed 2D critical energy (material.critical_energy: paper_eq41, an
#   effective toughness 0.28 G_c at h = dx), and bonds that also break in compression
#   (material.tension_only: false).
# What is reported: as in kalthoff_convergence (the crack direction 5-25 mm from the tips, crack
#   start, branching, a crack from the far edge, the dissipated energy); the experiment shows the
#   two cracks from the notch tips and no crack from the far edge.
# Cost (2-core CPU, f64): about 20 s a run.
# Run: python tools/kalthoff_convergence.py --run out/kalthoff_convergence (all three sweeps)
name: kalthoff_criterion
description: Kalthoff-Winkler at dx = 1 mm under the paper's Eq. 41 critical energy and with compressed bonds breaking
scene: kalthoff_winkler
base: [output.frames=3, lattice.dx=0.001, material.thickness=0.001]
runs:
  - label: c_eq41
    set: [material.critical_energy=paper_eq41]
    note: "m = 3, dx = 1 mm, the paper's Eq. 41 critical energy"
  - label: c_any
    set: [material.tension_only=false]
    note: "m = 3, dx = 1 mm, compressed bonds break too"
quick:   # dx = 2 mm, 40 us: the tool's smoke test (tests/test_kalthoff_convergence.py)
  - lattice.dx=0.002
  - material.thickness=0.002
  - boundary.0.region.x=[null, 0.003]
  - boundary.1.region.x=[null, 0.007]
  - time.t_end=40.0e-6
  - output.history_every=2.0e-6
