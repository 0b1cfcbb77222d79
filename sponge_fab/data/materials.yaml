# Material cards. Elastic constants are the small-strain tangent of the hyperelastic law.
# Units: C10 and moduli in MPa, D1 in 1/MPa, density in g/cm^3.
elite-double-8:
  label: Zhermack Elite Double 8 (neo-Hookean)
  source: Barvenik et al., Nat Commun 16, 7922 (2025), FE material card
  model: neo-hookean
  C10_MPa: 0.039
  D1_per_MPa: 0.00235294
  density_g_cm3: 1.05
