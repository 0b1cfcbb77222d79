# examples/sweep_lhs_E.yaml: 200 Latin-hypercube samples of L, R and the modulus around the
# gripper (the analytical model only: seconds)
base: ../templates/gripper4x2.yaml
vary:
  L: {min: 25, max: 46}
  R: {min: 8, max: 11}
  E: {min: 200 kPa, max: 0.26 MPa}   # units as in design files; bare numbers: mm, E in kPa
sampling: {method: lhs, n: 200, seed: 1}
stages: [analytical]
