# Edge-on impact of a double-notched plate: the Kalthoff-Winkler experiment.
# Source: J. F. Kalthoff & S. Winkler (1988), "Failure mode transition at high rates of shear
#   loading"; the peridynamic set-up of S. A. Silling (2003, "Dynamic fracture modeling with a
#   meshfree peridynamic code") and the PD literature after it. Not one of the paper's problems:
#   the field's standard test of crack paths under impact, and the case that shows whether the
#   model fractures a material with nu > 1/4 in plane strain (k_t < 0).
# Parameters: maraging steel 18Ni(300), E = 190 GPa, nu = 0.3, rho = 8000 kg/m^3,
#   G_c = 22,170 J/m^2 (K_Ic about 68 MPa m^0.5 in plane strain); plate 100 mm x 200 mm,
#   two notches 50 mm long from the impacted edge, 75 mm from the top and bottom edges
#   (50 mm apart); the edge between the notches pushed at 32 m/s (the projectile's
#   velocity, the usual PD idealisation of the impact), plane strain, thickness h = dx.
# Choices: notches as line pre-cracks (their 1.5 mm width is not modelled); tension-only
#   failure: with the energy criterion the impact front (v/c_p = 0.6 % strain) would also break
#   compressed bonds at once and cut the impacted strip loose (docs/theory.md, "Failure
#   criteria"); the
#   impacted particles (1.5 mm deep) never fail. dx = 0.5 mm, m = 3 (delta = 1.5 mm):
#   80,000 particles; at dx = 1 mm (delta = 3 mm, 6 % of the 50 mm between the notches) the
#   crack angle is not converged (below).
# What is reported: in the experiment the crack leaves each notch tip at about 70 degrees to
#   the notch line (brittle mode, impact speeds below about 40 m/s) and runs toward the opposite
#   edge; PD codes reproduce 65-70 degrees. Crack speed stays below the Rayleigh speed
#   (about 2,800 m/s for this steel).
# Converged (docs/verification/kalthoff_convergence.md: tools/kalthoff_convergence.py on
#   scenes/sweeps/kalthoff_convergence.yaml and kalthoff_projectile.yaml, f64, 90 us): the direction
#   of each crack 5-25 mm from its notch tip (cracks[].angles) at m = 3 is 62.5 / 69.0 / 66.7 /
#   66.5 deg at dx = 1 / 0.75 / 0.5 / 0.4 mm: 0.2 deg between the two finest, inside the 63-75 deg
#   of the PD literature and 3.5 deg below the experiment's about 70 deg; moving both notches by
#   dx/4 changes it by 0.3-0.9 deg at dx <= 0.75 mm; the two mirror cracks agree within 2 deg at
#   dx <= 0.75 mm (9.4 deg apart at 1 mm). At delta = 3 mm: 62.5 / 68.6 / 68.0 deg at m = 3 / 4 / 6.
#   Not converged: the kink at the tip (angle_deg, 1.5-3 delta: 46 / 68 / 61.5 / 63.8 deg).
#   With the pushed strip a crack grows from the far edge at every dx (from 29-41 us); with the
#   projectile it comes later (32 us at dx = 1 and 0.75 mm) and at dx = 0.5 mm only at 88 us, and
#   the dissipated energy is 15-32 % lower. The failure criterion does not remove it either
#   (kalthoff_criterion.yaml, dx = 1 mm): with the paper's Eq. 41 critical energy it comes at
#   25.3 us (branching at 29.6 us); with compressed bonds breaking too, the pushed strip's bonds
#   fail at once and no crack leaves a notch tip. The experiment shows no far-edge crack.
# Measured (this code, f64; sweep kalthoff_winkler; angle_deg of the crack analysis, the
#   direction 1.5-3 delta from the tip, mean of the two cracks):
#   default (nu = 0.3, dx = 0.5 mm): the cracks leave both notch tips at 15.8 us at 61.5 deg and
#     steepen to 68-74 deg 5-20 mm from the tip (the direction of the crack's particles seen from
#     the tip), then run to the top and bottom edges; maximum speed 2160 m/s (0.77 c_R,
#     c_R = 2803 m/s); energy balance error 0.08 %.
#   At the same resolution nu = 0.2 (k_t > 0) leaves at 69 deg, but nu = 0.25 (k_t about 0) at
#     45 deg, as standard bond-based PD (47 deg): two directions compete, the 45 deg diagonal of the
#     shear behind the notch tip and the about 70 deg of the mode-II kink, and which one wins
#     depends on the bond-pair stiffness and on the resolution.
#   At dx = 1 mm (--set lattice.dx=0.001 --set material.thickness=0.001): nu = 0.15 / 0.2 / 0.24 /
#     0.25 / 0.3 / 0.33 leave at 65 / 67 / 44 / 43 / 46 / 43 deg, bond-based 44 deg, plane stress
#     at nu = 0.3 45 deg.
# What decides the angle (cheap experiments at dx = 1 mm unless noted):
#   * the resolution: nu = 0.3 goes from 46 deg (dx = 1 mm) to 61.5 deg (dx = 0.5 mm); with the
#     failure energy of the paper's Eq. 39 (material.bond_energy=eq39, half the bond-pair terms)
#     it stays at 42 / 44 deg;
#   * the bond-pair stiffness: with k_t <= about 0 the model carries shear by central bond forces
#     only, like bond-based PD, and follows the 45 deg shear diagonal; nu <= 0.2 (k_t large and
#     positive) leaves at 65-69 deg at either resolution;
#   * not the impacted region's depth (3.5 mm instead of 1.5 mm, bond-based: 44 deg), nor
#     tension-only (without it the impact front breaks the compressed bonds along the notch line,
#     the impacted strip is cut loose and no crack leaves the notch tips);
#   * the energy criterion for bond-based PD: a constant critical stretch s > s0,
#     s0^2 = pi G_c/(3 (lambda' + mu) delta) (the PD literature's, same G_c), turns its 44 deg into
#     57 deg (the energy criterion lets the shortest bonds stretch sqrt(m) = 1.7 x more than the
#     longest, which favours the horizon-scale shear diagonal); for CBPD at nu = 0.3 it changes
#     nothing (44 deg), at nu = 0.2 little (69 deg). Measured by replacing the failure test at run
#     time, not an option of the code;
#   * the paper's rotation form of the bond-pair term at nu = 0.3 (k_t < 0) diverges at 23 us.
# The projectile instead of the pushed strip (scenes/kalthoff_winkler_projectile.yaml: a rigid
#   50 x 50 mm body of the experiment's mass per unit thickness at 32 m/s, penalty contact),
#   measured at dx = 0.5 mm, f64, 90 us, against this default (the crack analysis of summary.json,
#   its tracker on its own clock; and the direction of a total-least-squares line through the
#   particles with damage > 0.4 between 5 and 25 mm from each tip; both cracks the same to
#   0.1 deg in both runs):
#     | | pushed strip (default) | projectile |
#     | cracks start | 15.6 us | 17.0 us (contact from 0.2 us) |
#     | direction 5-25 mm from the tips (cracks[].angles; TLS at D > 0.4) | 66.7 deg; 66.1-66.5 | 58.6 deg; 57.8 |
#     | maximum speed | 2175 m/s | 2131 m/s |
#     | crack from the far edge | found at (99.75, 99.75) mm from 32.4 us; 136 damaged particles at x > 80 mm between the notch lines | none (0) |
#     | dissipated energy at 90 us | 6.57 J | 4.49 J |
#     | energy balance error | 0.08 % | 0.09 % |
#   The projectile decelerates from 32 to about 7 m/s, is in contact until 73.7 us and then
#   trails the plate at 7.4 m/s (it does not rebound: coefficient of restitution -0.23); peak
#   contact force 39 kN per 0.5 mm of thickness. So the far-edge crack of the default run is an
#   artefact of holding the strip at 32 m/s for 90 us; the short side branches remain with the
#   projectile, and the main cracks run 8 deg flatter than with the pushed strip (the experiment's
#   about 70 deg lies above both at this resolution; issue of convergence, not of the load).
# Variants: the coarser lattice: --set lattice.dx=0.001 --set material.thickness=0.001;
#   --set material.nu=0.25 (or 0.2, 0.33); the paper's rotation form of the bond-pair
#   term (unstable above nu = 1/4 once bonds break): --set material.pair_term=rotation; standard
#   bond-based PD: --set material.model=bond_based --set material.nu=0.25; plane stress:
#   --set material.plane=stress; nu = 0.3 / 0.2 and bond-based side by side:
#   python -m cbpd_taichi sweep scenes/sweeps/kalthoff_winkler.yaml
name: kalthoff_winkler
description: Kalthoff-Winkler edge-on impact of a double-notched steel plate (nu = 0.3)
geometry:
  shapes:
    - {type: rectangle, x: [0.0, 0.1], y: [0.0, 0.2]}          # [m]
  cracks:
    - {from: [-0.001, 0.075], to: [0.05, 0.075]}               # lower notch [m]
    - {from: [-0.001, 0.125], to: [0.05, 0.125]}               # upper notch [m]
lattice: {type: square, dx: 0.0005}
horizon: {m: 3, family: partial_area}
material:
  E: 190.0e9          # [Pa]
  nu: 0.3
  rho: 8000.0         # [kg/m^3]
  G_c: 22170.0        # [J/m^2]
  plane: strain
  thickness: 0.0005   # [m]
  tension_only: true
boundary:
  - type: velocity
    region: {type: rectangle, x: [null, 0.0015], y: [0.075, 0.125]}   # impacted edge
    components: [x]
    value: 32.0       # [m/s]
  - {type: no_fail, region: {type: rectangle, x: [null, 0.0035], y: [0.077, 0.123]}}
time:
  t_end: 90.0e-6      # [s]
  safety: 0.8
output:
  history_every: 1.0e-6
  frames: 18
  fields: [damage]
  magnification: 1
analysis:
  speed_window: 6.0e-6
  reference_angle_deg: 70   # the experiment's crack direction (Kalthoff & Winkler 1988), drawn in crack.png
