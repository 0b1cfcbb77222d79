# examples/sweep_L_and_h.yaml: the gripper's cylinder length against its thin row's wall
# (3 x 2 = 6 points, analytical model and mold checks; about 10 s on 2 cores)
base: ../templates/gripper4x2.yaml   # a design file (relative to this file) or an inline mapping
vary:
  L: {min: 25, max: 46, steps: 3}    # a range; `steps` only for grid sampling
  h.rows[0]: [1.2, 1.8]              # or a list of values
sampling: {method: grid}             # grid | random | lhs
stages: [analytical, molds-check]
