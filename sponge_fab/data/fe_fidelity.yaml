# Mesh and element settings of the FE validation, one entry per --fidelity level.
# maxh_* are target element sizes of the mid-surface mesh as a fraction of R (so they scale with
# the design); order is the polynomial order of the displacement (bending moments and hybrid
# rotations use order - 1); `refine` names the level used for the mesh-convergence check.
# Measured on a 1x2 L36 array (pcr error against maxh = 0.14 R): 0.4 R -0.8 %, 0.3 R -0.3 %,
# 0.2 R -0.05 %.
coarse:     {order: 2, maxh_cyl_per_R: 0.40, maxh_plate_per_R: 0.50, maxh_wall_per_R: 1.0, refine: default}
default:    {order: 2, maxh_cyl_per_R: 0.30, maxh_plate_per_R: 0.45, maxh_wall_per_R: 1.0, refine: fine}
fine:       {order: 2, maxh_cyl_per_R: 0.20, maxh_plate_per_R: 0.30, maxh_wall_per_R: 0.8, refine: extra-fine}
extra-fine: {order: 2, maxh_cyl_per_R: 0.14, maxh_plate_per_R: 0.20, maxh_wall_per_R: 0.6, refine: extra-fine}
