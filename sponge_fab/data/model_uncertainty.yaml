design: paper_L36 periodic 2x2 cell
L: 36.0
R: 10.0
load: follower
fidelity: coarse
points:
- h_over_R: 0.05
  shell_kpa: 0.0496
  shell_n: 3
  shell_dofs: 16317
  shell_s: 1.2
  solid_kpa: 0.05535
  solid_n: 3
  solid_dofs: 362409
  solid_s: 108.9
- h_over_R: 0.1
  shell_kpa: 0.30248
  shell_n: 3
  shell_dofs: 16317
  shell_s: 2.6
  solid_kpa: 0.31036
  solid_n: 3
  solid_dofs: 95016
  solid_s: 22.6
- h_over_R: 0.15
  shell_kpa: 0.85625
  shell_n: 2
  shell_dofs: 16317
  shell_s: 1.9
  solid_kpa: 0.9177
  solid_n: 3
  solid_dofs: 67287
  solid_s: 15.5
- h_over_R: 0.2
  shell_kpa: 1.55176
  shell_n: 2
  shell_dofs: 16317
  shell_s: 2.0
  solid_kpa: 1.62075
  solid_n: 2
  solid_dofs: 70833
  solid_s: 15.4
- h_over_R: 0.25
  shell_kpa: 2.55243
  shell_n: 2
  shell_dofs: 16317
  shell_s: 2.7
  solid_kpa: 2.55358
  solid_n: 2
  solid_dofs: 69105
  solid_s: 21.1
