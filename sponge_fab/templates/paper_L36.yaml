# Published 4x4 sample L2 (Barvenik et al., Nat Commun 16, 7922, 2025): measured pcr 0.79 kPa,
# two-lobe alternating-ellipses pattern.
name: paper_L36
description: Published 4x4 sample, L = 36 mm
material: elite-double-8
rows: 4
cols: 4
d: 30        # pitch, mm
R: 10        # cylinder mid-surface radius, mm
L: 36        # clear cylinder length between the plates, mm
t: 3         # plate thickness, mm
a: 3         # side wall thickness, mm
h: 1.5       # cylinder wall thickness, mm (all cells)
inlet:
  side: -x
  tube_od: 4
process: fdm-0.4
