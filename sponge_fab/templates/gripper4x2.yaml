# Selective test-tube gripper (Barvenik et al., Nat Commun 16, 7922, 2025, Fig. 6):
# two rows of four cells; row 0 (h = 1.5 mm) buckles first and grasps one row of tubes,
# row 1 (h = 2.5 mm) follows at a higher pressure. Published analytical pcr: 0.94 and 3.71 kPa.
# The paper does not state the cylinder length; L = 35 mm puts our default (Donnell) model at
# 0.93 and 3.39 kPa.
name: gripper4x2
description: Selective test-tube gripper, 2 rows x 4 cells
material: elite-double-8
rows: 2
cols: 4
d: 30
R: 10
L: 35
t: 3
a: 3
h:
  rows: [1.5, 2.5]   # one value per row: row 0 thin, row 1 thick
inlet:
  side: -x
  tube_od: 4
process: fdm-0.4
actuation:
  # Measured values from the paper (not predicted by sponge-fab): the pressure at which each row
  # holds a test tube.
  grasp:
    rows: [1.69, 4.05]   # kPa
  source: measured, Barvenik et al. 2025, Fig. 6 (grasp pressures)
