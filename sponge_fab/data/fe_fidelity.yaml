# Mesh and element settings of the FE validation, one entry per --fidelity level.
# maxh_* are target element sizes of the mid-surface mesh as a fraction of R (so they scale with
# the design); order is the polynomial order of the displacement (bending moments and hybrid
# rotations use order - 1); `coarser` and `refine` name the levels of the mesh check (the next
# coarser and the next finer mesh, docs/fe.md); `draft` and `extra-fine` are check levels only.
# Measured on a 1x2 L36 array (pcr error against maxh = 0.14 R): 0.4 R -0.8 %, 0.3 R -0.3 %,
# 0.2 R -0.05 %.
draft:      {order: 2, maxh_cyl_per_R: 0.55, maxh_plate_per_R: 0.65, maxh_wall_per_R: 1.2, refine: coarse}
coarse:     {order: 2, maxh_cyl_per_R: 0.40, maxh_plate_per_R: 0.50, maxh_wall_per_R: 1.0, coarser: draft, refine: default}
default:    {order: 2, maxh_cyl_per_R: 0.30, maxh_plate_per_R: 0.45, maxh_wall_per_R: 1.0, coarser: coarse, refine: fine}
fine:       {order: 2, maxh_cyl_per_R: 0.20, maxh_plate_per_R: 0.30, maxh_wall_per_R: 0.8, coarser: default, refine: extra-fine}
extra-fine: {order: 2, maxh_cyl_per_R: 0.14, maxh_plate_per_R: 0.20, maxh_wall_per_R: 0.6, coarser: fine, refine: extra-fine}
