# Two-fluid dispenser (Barvenik et al., Nat Commun 16, 7922, 2025, Fig. 7): a 2x1 array whose
# pores carry two tubes; the thin cell (h = 1.5 mm, fluid f2) pinches its tube first.
# Published: pcr 3.17 kPa (h = 2.5) and 0.63 kPa (h = 1.5). The length is not stated;
# L = 44 mm puts our default model at 2.56 and 0.63 kPa.
name: fluidic2x1
description: Two-channel fluidic switch, 1 row x 2 cells
material: elite-double-8
rows: 1
cols: 2
d: 30
R: 10
L: 44
t: 3
a: 3
h:
  cols: [2.5, 1.5]   # col 0 carries fluid f1, col 1 fluid f2
inlet:
  side: -y
  tube_od: 4
process: fdm-0.4
actuation:
  # Measured values from the paper (not predicted by sponge-fab): the pressure that pinches each
  # tube shut, and each tube's flow rate.
  grasp:
    cols: [3.30, 0.92]   # kPa
  flow:
    cols: [2.5, 4.0]     # mL/s
  source: measured, Barvenik et al. 2025, Fig. 7 (pinch pressures and flow rates)
