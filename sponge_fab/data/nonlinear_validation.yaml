# The nonlinear inflation (sponge-fab inflate) against the published measurements: pcr read from
# the pressure-volume path, our own runs (not published numbers). The planners read predicted
# contact onsets with the largest error here as their margin (sponge_fab/planning/onsets.py).
# Measured pcr: Barvenik et al., Nat Commun 16, 7922 (2025), Fig. 2 (also in published.yaml).
run: >-
  periodic 2x2 cell, coarse solid mesh, imperfection 0.05 h (the default) of the seed (mode 1
  and the lowest mode of each other lobe count within 5 %: L36 modes 1 and 9, L46 and L25 mode 1
  alone), maximum/knee rule (the knee where the tangents meet), whole default paths; round 2
  session 11 (docs/inflate.md, "The seed, round 2, session 11")
samples:
  - {id: L46, pcr_measured_kpa: 0.58, pcr_path_kpa: 0.564}
  - {id: L36, pcr_measured_kpa: 0.79, pcr_path_kpa: 0.886}
  - {id: L25, pcr_measured_kpa: 1.13, pcr_path_kpa: 1.409}
