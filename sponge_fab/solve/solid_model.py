"""From a design to solid buckling modes: mesh the body, fix the side walls (or make it periodic),
solve, read the modes per cell with the shell's post-processing (:mod:`sponge_fab.solve.modes`).

The run object offers what :func:`sponge_fab.solve.analyse.analyse` and
:mod:`sponge_fab.solve.output` read from a shell run (``solution``, ``readings``, ``points``,
``cells``, ``vertex_modes``, ``seconds`` and the mesh as ``shell``), so the result, the JSON, the
VTU and the pictures are the shell's, with ``model = "solid"``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import meshio
import ngsolve as ngs
import numpy as np

from sponge_fab.analytical import predict
from sponge_fab.design import Design
from sponge_fab.errors import StageError
from sponge_fab.mesh.solid import SolidMesh, mesh_body
from sponge_fab.solve.modes import CellMode, cell_modes
from sponge_fab.solve.solid import ShiftTooHigh, SolidBuckling, solid_space, solve_solid_buckling

# Lanczos shift as a fraction of the lowest analytical pcr (as for the shell; checked afterwards).
SHIFT_FRACTION = 0.5
# A mode 1 below this fraction of the analytical pcr is not believed (the analytical model has stayed
# within 25 % of FE on every sample; a solid at h/R = 0.1 on too coarse tets returned 0.4 % of it).
SPURIOUS_FRACTION = 0.2


@dataclass
class SolidRun:
    """One solved solid model (see the module docstring)."""

    body: SolidMesh
    solution: SolidBuckling
    points: np.ndarray
    cells: list[tuple[int, int, float, float, np.ndarray]]
    readings: list[list[CellMode]] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)
    shift_mpa: float = 0.0  # the Lanczos shift used (0 after the unshifted fallback)
    fallback: str = ""  # why the shifted solve was replaced by an unshifted one ("" if it was not)
    cache: dict[str, Any] = field(default_factory=dict, repr=False)  # derived data of the outputs

    @property
    def shell(self) -> SolidMesh:
        """The mesh, under the name the shell's output code reads (its boundary triangles)."""
        return self.body

    def vertex_modes(self, k: int) -> np.ndarray:
        """Nodal displacement (nv, 3) of mode ``k``, scaled so that the longest vertex
        displacement vector has length 1."""
        disp = self.solution.modes[k][self.solution.space.vertex_dofs]
        return disp / (float(np.linalg.norm(disp, axis=1).max()) or 1.0)

    def to_meshio(self, n_modes: int | None = None) -> meshio.Mesh:
        """The tetrahedra (corner vertices) with every mode shape as point data (for ParaView)."""
        tets = np.array([[v.nr for v in el.vertices] for el in self.body.mesh.Elements(ngs.VOL)])
        data = {}
        for k in range(min(n_modes or len(self.solution.modes), len(self.solution.modes))):
            data[f"mode_{k + 1}_{self.solution.pcr_mpa[k] * 1000.0:.4f}kPa"] = self.vertex_modes(k)
        return meshio.Mesh(self.points, [("tetra", tets)], point_data=data)


def run_solid(
    design: Design,
    fidelity: str = "default",
    periodic: bool = False,
    n_modes: int = 12,
    follower: bool = True,
) -> SolidRun:
    """Mesh the body of ``design`` at ``fidelity``, solve ``n_modes`` buckling modes, read them."""
    t0 = time.perf_counter()
    body = mesh_body(design, fidelity, periodic)
    mat = design.material
    space = solid_space(body, mat.E_mpa, mat.nu, periodic=periodic)
    shift = SHIFT_FRACTION * min(c.buckling.pcr_mpa for c in predict(design))
    fallback = ""
    try:
        try:
            sol = solve_solid_buckling(space, n_modes, follower, shift)
        except ShiftTooHigh as exc:  # FE far below the analytical estimate: solve unshifted (slower)
            fallback = f"the shifted solid solve was refused ({exc}); solved unshifted"
            shift = 0.0
            sol = solve_solid_buckling(space, n_modes, follower)
    except StageError:
        raise
    except Exception as exc:  # NGSolve raises plain exceptions (e.g. a singular factorisation)
        raise StageError(f"solid FE solve failed on {design.name}: {exc}") from None
    floor = SPURIOUS_FRACTION * min(c.buckling.pcr_mpa for c in predict(design))
    if sol.pcr_mpa[0] < floor:
        raise StageError(
            f"solid FE on {design.name}: mode 1 at {1000 * sol.pcr_mpa[0]:.4g} kPa is below "
            f"{SPURIOUS_FRACTION:.0%} of the analytical estimate: a spurious mode (mesh too coarse "
            "for the wall?); try a finer --fidelity"
        )
    points = np.array([p.p for p in body.mesh.ngmesh.Points()])[: body.mesh.nv]
    run = SolidRun(body, sol, points, cylinder_vertices(body, design.d), shift_mpa=shift, fallback=fallback)
    geo = body.geometry
    z_mid = 0.5 * (geo.z_bottom + geo.z_top)
    run.readings = [
        cell_modes(points, run.vertex_modes(k), run.cells, z_mid, geo.L) for k in range(len(sol.modes))
    ]
    run.seconds = {"mesh": body.seconds, **sol.seconds, "total": time.perf_counter() - t0}
    return run


def cylinder_vertices(body: SolidMesh, d: float, face: str = "cyl"):
    """Per cylinder: (row, col, x, y of its axis, vertex mask) of its cavity-side face (radius
    R + h/2), or with ``face="pore"`` of its pore face (radius R - h/2)."""
    mesh = body.mesh
    names = mesh.GetBoundaries()
    members: dict[str, set[int]] = {}
    for el in mesh.Elements(ngs.BND):
        if names[el.index].startswith(f"{face}_"):
            members.setdefault(names[el.index], set()).update(v.nr for v in el.vertices)
    out = []
    for i in range(body.geometry.rows):
        for j in range(body.geometry.cols):
            mask = np.zeros(mesh.nv, dtype=bool)
            mask[list(members[f"{face}_{i}_{j}"])] = True
            out.append((i, j, (j + 0.5) * d, (i + 0.5) * d, mask))
    return out
