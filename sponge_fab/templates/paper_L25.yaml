# Published 4x4 sample L3 (Barvenik et al., Nat Commun 16, 7922, 2025): measured pcr 1.13 kPa,
# three-lobe pattern.
name: paper_L25
description: Published 4x4 sample, L = 25 mm
material: elite-double-8
rows: 4
cols: 4
d: 30        # pitch, mm
R: 10        # cylinder mid-surface radius, mm
L: 25        # clear cylinder length between the plates, mm
t: 3         # plate thickness, mm
a: 3         # side wall thickness, mm
h: 1.5       # cylinder wall thickness, mm (all cells)
inlet:
  side: -x
  tube_od: 4
process: fdm-0.4
