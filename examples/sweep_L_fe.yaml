# examples/sweep_L_fe.yaml: the gripper's length from 25 to 46 mm with the FE buckling stage
# at coarse (8 points, every cell of each must get an FE pcr; minutes)
base: ../templates/gripper4x2.yaml
vary:
  L: {min: 25, max: 46, steps: 8}
sampling: {method: grid}
stages: [analytical, {fe: {fidelity: coarse}}]
