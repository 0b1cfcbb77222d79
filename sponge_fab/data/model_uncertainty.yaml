# Shell vs solid pcr over h/R (see sponge_fab/solve/uncertainty.py)
design: paper_L36 periodic 2x2 cell (h varied)
L: 36.0
R: 10.0
load: follower
fidelity: coarse
note: made by validate/sweep_model.py's computation on a shared 2-core machine; times
  are wall seconds under load
points:
- h_over_R: 0.1
  shell_kpa: 0.30248
  shell_n: 3
  shell_dofs: 16317
  shell_s: 62.1
  solid_kpa: 0.31036
  solid_n: 3
  solid_dofs: 95016
  solid_s: 392.2
- h_over_R: 0.15
  shell_kpa: 0.85625
  shell_n: 2
  shell_dofs: 16317
  shell_s: 95.7
  solid_kpa: 0.9177
  solid_n: 3
  solid_dofs: 67287
  solid_s: 449.3
- h_over_R: 0.2
  shell_kpa: 1.55176
  shell_n: 2
  shell_dofs: 16317
  shell_s: 32.2
  solid_kpa: 1.62075
  solid_n: 2
  solid_dofs: 70833
  solid_s: 131.0
- h_over_R: 0.25
  shell_kpa: 2.55243
  shell_n: 2
  shell_dofs: 16317
  shell_s: 31.3
  solid_kpa: 2.55358
  solid_n: 2
  solid_dofs: 69105
  solid_s: 389.8
