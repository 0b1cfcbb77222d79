"""From a design to a solid model run: mesh the body, fix the side walls (or make it periodic),
assemble once (:func:`sponge_fab.solve.solid.assemble_solid_forms`), and hand the forms to the
shell's machinery: :class:`SolidModelRun` is a :class:`~sponge_fab.solve.model.ModelRun`, so the
spectral windows per group, the Cholesky proof of the first shift, the per-cell readings, the
one-mode mesh check, the result, the JSON and the pictures are the shell's, with
``model = "solid"``; the VTU holds the tetrahedra.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import meshio
import ngsolve as ngs
import numpy as np

from sponge_fab import progress
from sponge_fab.design import Design
from sponge_fab.errors import StageError
from sponge_fab.mesh.budget import check_size
from sponge_fab.mesh.solid import SolidMesh, mesh_body
from sponge_fab.solve.model import ModelRun
from sponge_fab.solve.solid import SolidSpace, assemble_solid_forms, solid_space

# A mode 1 below this fraction of the analytical pcr is not believed (the analytical model has stayed
# within 25 % of FE on every sample; a solid at h/R = 0.1 on too coarse tets returned 0.4 % of it).
SPURIOUS_FRACTION = 0.2


@dataclass
class SolidModelRun(ModelRun):
    """A solid model run: the mesh (under the shell's name ``shell``) is a :class:`SolidMesh`."""

    @property
    def space(self) -> SolidSpace:
        return self.forms.space  # type: ignore[return-value]

    def vertex_displacement(self, vec: np.ndarray) -> np.ndarray:
        return vec[self.space.vertex_dofs]

    def to_meshio(self, n_modes: int | None = None) -> meshio.Mesh:
        """The tetrahedra (corner vertices) with every mode shape as point data (for ParaView)."""
        mesh = self.shell.mesh
        tets = np.array([[v.nr for v in el.vertices] for el in mesh.Elements(ngs.VOL)])
        data = {}
        for k in range(min(n_modes or len(self.modes), len(self.modes))):
            data[f"mode_{k + 1}_{self.pcr_mpa[k] * 1000.0:.4f}kPa"] = self.vertex_modes(k)
        return meshio.Mesh(self.points, [("tetra", tets)], point_data=data)


def build_solid_model(
    design: Design, fidelity: str = "default", periodic: bool = False, follower: bool = True
) -> SolidModelRun:
    """Mesh the body of ``design`` at ``fidelity`` and assemble its forms (no eigen-solve yet)."""
    t0 = time.perf_counter()
    check_size(design, "solid", fidelity, periodic)  # refused before the mesh is made
    with progress.step(f"solid mesh ({fidelity})"):
        body = mesh_body(design, fidelity, periodic)
    mat = design.material
    space = solid_space(body, mat.E_mpa, mat.nu, periodic=periodic)
    check_size(design, "solid", fidelity, periodic, exact=space.fes.ndof)  # and before any assembly
    try:
        forms = assemble_solid_forms(space, follower)
    except StageError:
        raise
    except Exception as exc:  # NGSolve raises plain exceptions
        raise StageError(f"solid FE assembly failed on {design.name}: {exc}") from None
    points = body.rest_points()
    geo = body.geometry
    run = SolidModelRun(
        body,  # type: ignore[arg-type]
        forms,
        points,
        cylinder_vertices(body, design.d),
        0.5 * (geo.z_bottom + geo.z_top),
        geo.L,
    )
    run.seconds = {"mesh": body.seconds, **forms.seconds, "model": time.perf_counter() - t0}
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
