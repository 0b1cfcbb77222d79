"""Surface meshing of a :class:`~sponge_fab.mesh.surfaces.MidSurface` with netgen, curved to
the OpenCascade geometry (second order or higher), ready for the NGSolve shell solver.

Why netgen rather than gmsh here: the HHJ shell needs curved (isoparametric) surface elements on
the exact cylinder geometry, and netgen's ``Mesh.Curve(order)`` projects onto the same OCC faces
that carry the region names, so nothing is converted between two meshers. Other stages get the
mesh as a meshio object through :func:`sponge_fab.solve.output.to_meshio`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import ngsolve as ngs
from netgen.occ import OCCGeometry

from sponge_fab.choices import FIDELITIES as FIDELITIES  # re-exported by sponge_fab.mesh
from sponge_fab.mesh.sizes import fidelity_table as fidelity_table  # re-exported
from sponge_fab.mesh.sizes import shell_maxh
from sponge_fab.mesh.surfaces import MidSurface


@dataclass(frozen=True)
class ShellMesh:
    """A curved NGSolve surface mesh with named regions, plus the data the solver needs.

    ``thickness_mm`` maps every region name to its wall thickness; ``order`` is the geometry
    (and displacement) order; ``seconds`` the meshing wall time.
    """

    mesh: ngs.Mesh
    surface: MidSurface
    order: int
    maxh_mm: dict[str, float]
    seconds: float

    @property
    def thickness_mm(self) -> dict[str, float]:
        return self.surface.thickness_mm


def maxh_for(surface: MidSurface, R: float, level: str) -> dict[str, float]:
    """Target element size (mm) per region kind at a fidelity level (sizes scale with R)."""
    return shell_maxh(R, level)


def mesh_surface(surface: MidSurface, maxh: dict[str, float], order: int) -> ShellMesh:
    """Mesh every face with the size of its kind (``maxh`` keyed by name prefix) and curve it."""
    start = time.perf_counter()
    for face in surface.shape.faces:
        face.maxh = maxh[face.name.split("_")[0]]
    ngmesh = OCCGeometry(surface.shape).GenerateMesh(maxh=max(maxh.values()))
    mesh = ngs.Mesh(ngmesh)
    mesh.Curve(order)
    return ShellMesh(mesh, surface, order, dict(maxh), time.perf_counter() - start)
