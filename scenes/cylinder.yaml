# Fragmentation of a thick cylinder under an internal pressure pulse.
# Source: Zhou et al., Eng. Fract. Mech. 2017, Sec. 5.3, Figs. 22-26, Table 4; after
#   Rabczuk & Belytschko.
#
# Parameters from the paper: inner radius 80 mm, outer radius 150 mm, E = 200 GPa,
#   rho = 7800 kg/m^3, nu = 0.2, internal pressure p(t) = p0 exp(-t/t0), p0 = 10 GPa,
#   t0 = 0.1 ms, 12,668 particles (dx = 2 mm), lattice orientation 0/15/30/45 deg.
# Choices the paper leaves open:
#   * K_Ic: neither reading of the printed "6.0 GPa m^0.5" reproduces the paper (measured,
#     corrected 2D critical energy): 6.0 GPa m^0.5 (G_c = 1.7e8 J/m^2, critical stretch
#     about 0.4) breaks no bond at all by 75 us; 6.0 MPa m^0.5 (G_c = 173 J/m^2) crushes the
#     inner wall at once (the energy criterion also breaks compressed bonds, and 10 GPa
#     strains the wall by several per cent) and the rest of the cylinder never fractures.
#     The shipped value K_Ic = 1.0 GPa m^0.5 lies between (a choice, not the paper's number):
#     radial cracks start at the inner wall at about 32 us and the cylinder is in 8 fragments
#     at 75 us (paper: 16), the paper's mechanism.
#     Rerun the printed readings with --set material.K_Ic=6.0e9 or --set material.K_Ic=6.0e6;
#   * failure in tension only (material.tension_only: true): with the paper's criterion, which
#     also breaks compressed bonds, the 10 GPa pulse crushes the innermost particle ring within
#     2 us, the pressure (a body force on that ring) stops reaching the cylinder and nothing
#     else breaks (measured: --set material.tension_only=false);
#   * the pressure acts as a radial body force p/dx on the innermost particle ring (one dx
#     deep), following the particles as they move; m = 3; plane strain; h = dx.
# What the paper reports: macro-cracks at the inner wall by 50 us, fragments flying apart
#   by 75 us; 16 / 12 / 12 / 11 fragments at 0 / 15 / 30 / 45 degrees.
# Variants (documented --set overrides): --set lattice.angle=15 | 30 | 45
name: cylinder
description: Cylinder fragmenting under internal pressure (paper Sec. 5.3; orientation by --set)
geometry:
  shapes:
    - {type: annulus, center: [0.0, 0.0], r: [0.08, 0.15]}      # [m]
lattice: {type: square, dx: 0.002, angle: 0.0}
horizon: {m: 3}
material:
  E: 200.0e9          # [Pa]
  nu: 0.2
  rho: 7800.0         # [kg/m^3]
  K_Ic: 1.0e9         # [Pa m^0.5]  (paper prints 6.0 GPa m^0.5, see above)
  plane: strain
  thickness: 0.002    # [m]
  tension_only: true  # see the header
boundary:
  - type: pressure
    region: {type: annulus, center: [0.0, 0.0], r: [0.0, 0.082]}
    center: [0.0, 0.0]
    value: 10.0e9       # [Pa]
    time: {type: exp, tau: 1.0e-4}   # [s]
time:
  t_end: 75.0e-6      # [s]
  safety: 0.8
output:
  history_every: 0.5e-6
  frames: 15
  fields: [damage]
  magnification: 1
analysis:
  min_fragment: 20
reference:
  n_fragments: 16
