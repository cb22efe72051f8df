# Dynamic crack branching in a pre-notched plate under tension.
# Source: Zhou et al., Eng. Fract. Mech. 2017, Sec. 5.2, Figs. 16-21, Table 3 (sample 2).
#
# Parameters from the paper: rho = 2450 kg/m^3, E = 32 GPa, nu = 0.2, G_c = 3 J/m^2,
#   traction sigma(t) = sigma0 t/t0 up to t0, sigma0 after (Eq. 49), sigma0 = 1 MPa on the
#   top and bottom edges, t0 = 50 us; dx = 0.5 mm, delta = 1.5 mm, dt = 0.05 us.
# Choices the paper leaves open: plate 100 mm x 40 mm with a notch from the left edge to
#   the centre at mid-height (the Song, Wang & Belytschko set-up the paper follows); the
#   traction is a body force on the top and bottom particle rows carrying sigma x length x h
#   (on any lattice and spacing); those rows never fail; plane strain; thickness h = dx. 200 x 80 = 16,000 particles (the paper counts 17,200).
#   Critical bond energy: the paper's own Eq. 41 (critical_energy: paper_eq41), which in 2D
#   stores G_eff = 8 h/(3 pi delta) G_c = 0.28 G_c at h = dx (physics notes sec. 5). With the
#   corrected 2D w_c = 3 G_c/(2 h delta^3) (--set material.critical_energy=corrected) the
#   crack starts at about 45 us and has not branched by 80 us (measured); the paper's 18 us
#   initiation fits the lower fracture energy of Eq. 41.
# What the paper reports: initiation at about 18 us, branching at about 38-40 us near
#   x = 0.069 m, branches reach the right edge at about 62 us, crack speed 0.53-0.69 c_R
#   (1123-1462 m/s, c_R = 2119 m/s).
# Variants (documented --set overrides):
#   m-convergence (Table 3, delta = 1.5 mm fixed): sample 1 --set lattice.dx=0.001 (m = 1.5),
#     sample 2 (default, m = 3), sample 3 --set lattice.dx=0.00025 (m = 6)
#   hexagonal arrangement: --set lattice.type=hex
name: crack_branching
description: Crack branching in a pre-notched plate under ramped tension (paper Sec. 5.2)
geometry:
  shapes:
    - {type: rectangle, x: [0.0, 0.1], y: [0.0, 0.04]}         # [m]
  cracks:
    - {from: [-0.001, 0.02], to: [0.05, 0.02]}                 # [m]
lattice: {type: square, dx: 0.0005}
horizon: {delta: 0.0015, family: partial_area}                 # [m]
material:
  E: 32.0e9           # [Pa]
  nu: 0.2
  rho: 2450.0         # [kg/m^3]
  G_c: 3.0            # [J/m^2]
  plane: strain
  thickness: 0.0005   # [m]
  critical_energy: paper_eq41   # the paper's Eq. 41 (see the header)
boundary:
  - type: traction
    region: {type: rectangle, x: [null, null], y: [0.0395, 0.04]}
    value: [0.0, 1.0e6]              # [Pa] on the top row (layer depth from the lattice)
    time: {type: ramp, t1: 50.0e-6}  # [s]
  - type: traction
    region: {type: rectangle, x: [null, null], y: [0.0, 0.0005]}
    value: [0.0, -1.0e6]
    time: {type: ramp, t1: 50.0e-6}
  - {type: no_fail, region: {type: rectangle, y: [0.0385, 0.04]}}
  - {type: no_fail, region: {type: rectangle, y: [0.0, 0.0015]}}
time:
  t_end: 80.0e-6      # [s]
  dt: 0.05e-6         # [s] as in the paper
output:
  history_every: 0.5e-6
  frames: 16
  fields: [damage, energy]
  magnification: 100
analysis:
  speed_window: 4.0e-6
reference:
  t_crack_init: 18.0e-6
  t_branch: 39.0e-6
  branch_x: 0.069
  crack_speed_max: 1462.0
