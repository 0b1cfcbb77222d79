# Mesh and element settings of the FE validation, one entry per --fidelity level.
# maxh_* are target element sizes (mm) of the mid-surface mesh; order is the polynomial order of
# the displacement (bending moments and hybrid rotations use order - 1). `refine` is the level used
# for the mesh-convergence check of the chosen level (pcr at both is reported).
coarse:  {order: 2, maxh_cyl_per_R: 0.30, maxh_plate_per_R: 0.45, maxh_wall_per_R: 1.0, refine: default}
default: {order: 2, maxh_cyl_per_R: 0.20, maxh_plate_per_R: 0.30, maxh_wall_per_R: 0.8, refine: fine}
fine:    {order: 2, maxh_cyl_per_R: 0.14, maxh_plate_per_R: 0.20, maxh_wall_per_R: 0.6, refine: fine}
