"""From a design to buckling modes: mesh the mid-surface, set supports, solve, read the modes.

Choices (see docs/fe.md): a linear HHJ Koiter shell on the mid-surfaces (cylinders h_ij, plates
t, side walls a), plane-stress small-strain tangent of the material card, cavity pressure as a
follower load on every face, side walls clamped (as in the published experiments) or a 2 x 2
periodic supercell without walls whose rigid translation is removed by pinning one vertex.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import ngsolve as ngs
import numpy as np

from sponge_fab.analytical import predict
from sponge_fab.design import Design
from sponge_fab.errors import StageError
from sponge_fab.mesh import ShellMesh, cavity_surface, fidelity_table, maxh_for, mesh_surface
from sponge_fab.solve.buckling import BucklingSolution, ShiftTooHigh, solve_buckling
from sponge_fab.solve.modes import CellMode, cell_modes, vertex_displacement
from sponge_fab.solve.shell import shell_space

N_MODES = 12
# Lanczos shift, as a fraction of the lowest analytical pcr: the analytical model has stayed within
# 25 % of FE and measurements on every published sample, so half of it is safely below mode 1.
SHIFT_FRACTION = 0.5


@dataclass
class ModelRun:
    """One solved model: mesh, buckling solution, vertex data and per-mode cell readings."""

    shell: ShellMesh
    solution: BucklingSolution
    points: np.ndarray  # (nv, 3) vertex coordinates, mm
    cells: list[tuple[int, int, float, float, np.ndarray]]  # row, col, x, y, vertex mask
    readings: list[list[CellMode]]
    seconds: dict[str, float]

    def vertex_modes(self, k: int) -> np.ndarray:
        """Nodal displacement (nv, 3) of mode ``k`` (max |u| scaled to 1)."""
        fes_u = self.solution.space.fes.components[0]
        disp = vertex_displacement(self.solution.modes[k], fes_u.ndof // 3, len(self.points))
        return disp / (np.abs(disp).max() or 1.0)


def run_model(design: Design, fidelity: str = "default", periodic: bool = False,
              n_modes: int = N_MODES, follower: bool = True) -> ModelRun:
    """Mesh ``design`` at ``fidelity``, solve the ``n_modes`` lowest buckling modes and read them."""
    t0 = time.perf_counter()
    cfg = fidelity_table()[fidelity]
    surface = cavity_surface(design, periodic)
    shell = mesh_surface(surface, maxh_for(surface, design.R, fidelity), cfg["order"])
    mat = design.material
    space = shell_space(shell, mat.E_mpa, mat.nu, clamped=None if periodic else "wall_.*",
                        periodic=periodic)
    fixed = _pin_one_vertex(space) if periodic else None
    try:
        shift = SHIFT_FRACTION * min(c.buckling.pcr_mpa for c in predict(design))
        try:
            sol = solve_buckling(space, n_modes, sign=1.0, follower=follower, extra_fixed=fixed,
                                 shift_mpa=shift)
        except ShiftTooHigh:  # FE far below the analytical estimate: solve unshifted (slower)
            sol = solve_buckling(space, n_modes, sign=1.0, follower=follower, extra_fixed=fixed)
    except StageError:
        raise
    except Exception as exc:  # NGSolve raises plain exceptions (e.g. a singular factorisation)
        raise StageError(f"FE solve failed on {design.name}: {exc}") from None
    mesh = shell.mesh
    points = np.array([p.p for p in mesh.ngmesh.Points()])
    cells = _cell_vertices(mesh, design, periodic, points)
    run = ModelRun(shell, sol, points, cells, [], {})
    z_mid = 0.5 * (surface.z_bottom + surface.z_top)
    length = surface.z_top - surface.z_bottom
    run.readings = [cell_modes(points, run.vertex_modes(k), cells, z_mid, length)
                    for k in range(len(sol.modes))]
    run.seconds = {"mesh": shell.seconds, **sol.seconds, "total": time.perf_counter() - t0}
    return run


def _cell_vertices(mesh: ngs.Mesh, design: Design, periodic: bool, points: np.ndarray):
    names = mesh.GetBoundaries()
    members: dict[str, set[int]] = {}
    for el in mesh.Elements(ngs.BND):
        name = names[el.index]
        if name.startswith("cyl_"):
            members.setdefault(name, set()).update(v.nr for v in el.vertices)
    rows, cols = (2, 2) if periodic else (design.rows, design.cols)
    out = []
    for i in range(rows):
        for j in range(cols):
            mask = np.zeros(len(points), dtype=bool)
            mask[list(members[f"cyl_{i}_{j}"])] = True
            out.append((i, j, (j + 0.5) * design.d, (i + 0.5) * design.d, mask))
    return out


def _pin_one_vertex(space) -> list[int]:
    """The three displacement dofs of one free plate vertex: removes the supercell's rigid
    translations (the load is self-equilibrated, so the pin carries no force)."""
    mesh = space.shell.mesh
    names = mesh.GetBoundaries()
    for el in mesh.Elements(ngs.BND):
        if names[el.index] == "plate_bottom":
            for v in el.vertices:
                dofs = space.fes.GetDofNrs(ngs.NodeId(ngs.VERTEX, v.nr))[:3]
                if all(space.free[d] for d in dofs):
                    return list(dofs)
    raise StageError("periodic supercell: found no free plate vertex to pin")
