# examples/sweep_L_and_h.yaml: the gripper's cylinder length against its thin row's wall
# (4 x 3 = 12 points, analytical model and mold checks; about 20 s on 2 cores)
base: ../templates/gripper4x2.yaml   # a design file (relative to this file) or an inline mapping
vary:
  L: {min: 25, max: 46, steps: 4}    # a range; `steps` only for grid sampling
  h.rows[0]: [1.2, 1.5, 1.8]         # or a list of values
sampling: {method: grid}             # grid | random | lhs
stages: [analytical, molds-check]
