# Mesh and element settings of the SOLID FE model (validate --model solid), per --fidelity level.
# maxh_* are target tetrahedron sizes as a fraction of R; order is the displacement order (the
# pressure field is discontinuous of order - 2, condensed element by element); `refine` names the
# level of the mesh-convergence check.
coarse:     {order: 3, maxh_cyl_per_R: 0.40, maxh_plate_per_R: 0.50, maxh_wall_per_R: 1.0, refine: default}
default:    {order: 3, maxh_cyl_per_R: 0.30, maxh_plate_per_R: 0.45, maxh_wall_per_R: 1.0, refine: fine}
fine:       {order: 3, maxh_cyl_per_R: 0.20, maxh_plate_per_R: 0.30, maxh_wall_per_R: 0.8, refine: fine}
