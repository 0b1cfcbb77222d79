# Mesh and element settings of the SOLID FE model (validate --model solid), per --fidelity level.
# maxh_* are target tetrahedron sizes as a fraction of R; order is the displacement order (the
# pressure field is discontinuous of order - 2, condensed element by element); `coarser` and
# `refine` name the levels of the mesh check (coarse has no coarser level: it is checked against
# the finer one). Measured on the periodic 2x2 cell of paper_L36 (P3):
# maxh_cyl 0.6 R -> 0.45 R changes pcr by -0.03 % (follower) and -0.03 % (dead).
coarse:     {order: 3, maxh_cyl_per_R: 0.60, maxh_plate_per_R: 0.70, maxh_wall_per_R: 1.0, refine: default}
default:    {order: 3, maxh_cyl_per_R: 0.45, maxh_plate_per_R: 0.60, maxh_wall_per_R: 1.0, coarser: coarse, refine: fine}
fine:       {order: 3, maxh_cyl_per_R: 0.30, maxh_plate_per_R: 0.45, maxh_wall_per_R: 0.8, coarser: default, refine: fine}
