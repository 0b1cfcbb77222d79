# Published reference values the project validates against.
# Source: K. Barvenik, M. Bonthron, A. Jones, E. Tubaldi, "Soft porous metamaterials
# using inflation-induced buckling for smart actuation", Nat Commun 16, 7922 (2025),
# doi:10.1038/s41467-025-63072-3; material card from the authors' public FE input decks.
# Units: lengths mm, pressures kPa, flow mL/s.
material:
  name: Zhermack Elite Double 8
  C10_MPa: 0.039
  D1_per_MPa: 0.00235294
  density_g_cm3: 1.05

# Three 4x4 samples, side walls fixed, inflated by volume control.
samples:
  - {id: L46, template: paper_L46.yaml, rows: 4, cols: 4, R: 10, h: 1.5, t: 3, a: 3, d: 30, L: 46,
     pcr_experiment: 0.58, pcr_fe: 0.57, pcr_analytical: 0.59, n: 2, pattern: diamond}
  - {id: L36, template: paper_L36.yaml, rows: 4, cols: 4, R: 10, h: 1.5, t: 3, a: 3, d: 30, L: 36,
     pcr_experiment: 0.79, pcr_fe: 0.79, pcr_analytical: 0.96, n: 2, pattern: alternating-ellipses}
  - {id: L25, template: paper_L25.yaml, rows: 4, cols: 4, R: 10, h: 1.5, t: 3, a: 3, d: 30, L: 25,
     pcr_experiment: 1.13, pcr_fe: 1.16, pcr_analytical: 1.39, n: 3, pattern: three-lobe}

# Selective test-tube gripper, 4x2 cells: one row of four with h = 1.5, the other h = 2.5
# (other dimensions as the samples; the cylinder length is not stated in the paper).
gripper_4x2:
  rows:
    - {h: 1.5, pcr_analytical: 0.94, p_grasp_experiment: 1.69}
    - {h: 2.5, pcr_analytical: 3.71, p_grasp_experiment: 4.05}

# Two-fluid dispenser, 2x1 cells; each pore carries a tube pinched shut at p_pinch.
fluidic_2x1:
  cells:
    - {h: 2.5, pcr: 3.17, p_pinch: 3.30, flow_mL_s: 2.5, fluid: f1}
    - {h: 1.5, pcr: 0.63, p_pinch: 0.92, flow_mL_s: 4.0, fluid: f2}
  demonstrated_eta_percent: [0, 5, 20, 40, 50]

# Periodic 2x2 supercell study (h/R = 0.15): pattern by Rbar = R/L.
pattern_regimes:
  - {Rbar_max: 0.185, pattern: diamond}
  - {Rbar_min: 0.185, Rbar_max: 0.25, pattern: diamond-then-alternating-ellipses}
  - {Rbar_min: 0.25, pattern: alternating-ellipses}
