"""The elastomer body as a netgen OCC solid with named faces, and its curved tetrahedral mesh.

The solid is the body the STEP export holds (:func:`sponge_fab.geometry.cad.body_solid`), built
again in netgen's OCC so that the mesher sees the faces that carry the names: the walled block,
minus every pore (radius ``R - h_ij/2``, full height), minus the cavity between the plates around
the cylinders (radius ``R + h_ij/2``). Real wall, plate and side-wall thickness, real joints.
The inlet fitting and its bore are **omitted**: the side wall is closed there (the bore's 2 mm
hole in a 3 mm wall is far from the cylinders; the cavity pressure is unchanged).

With ``periodic=True`` the solid is a 2 x 2 supercell of the design's first cell: no side walls,
the plates' faces at x = 0, 2d and y = 0, 2d identified (netgen periodic meshing).

Face names (the contract with the solver and the deck writer):

* cavity faces (loaded by the pressure): ``cyl_i_j`` (outer face of cylinder i, j),
  ``plate_bottom`` / ``plate_top`` (inner plate faces), ``wall_xmin`` ... ``wall_ymax`` (inner
  faces of the side walls);
* ``pore_i_j`` (the cylinder's inner face), ``outer_bottom`` / ``outer_top`` (outer plate
  faces), ``outer_xmin`` ... ``outer_ymax`` (outer faces of the side walls, the supports);
* periodic faces ``periodic_xmin`` / ``periodic_xmax`` / ``periodic_ymin`` / ``periodic_ymax``.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import ngsolve as ngs
import numpy as np
from netgen import occ
from netgen.occ import OCCGeometry

from sponge_fab.design import Design
from sponge_fab.errors import StageError
from sponge_fab.mesh.sizes import solid_fidelity_table as solid_fidelity_table  # re-exported
from sponge_fab.mesh.sizes import solid_maxh as solid_maxh  # re-exported

CAVITY = "cyl_.*|plate_.*|wall_.*"
SUPPORTS = "outer_x.*|outer_y.*"
_EPS = 1e-6


@dataclass(frozen=True)
class BodyGeometry:
    """The named OCC solid and its frame (mm): cell layout, plate planes, periodic size."""

    shape: occ.TopoDS_Shape
    rows: int
    cols: int
    d: float
    t: float
    L: float
    period: tuple[float, float] | None
    h_cells: dict[tuple[int, int], float]
    a: float

    @property
    def z_bottom(self) -> float:
        """Bottom of the clear cylinder length (inner face of the bottom plate)."""
        return self.t

    @property
    def z_top(self) -> float:
        return self.t + self.L


@dataclass(frozen=True)
class SolidMesh:
    """A curved NGSolve tetrahedral mesh of the body with named faces (see module docstring)."""

    mesh: ngs.Mesh
    geometry: BodyGeometry
    order: int
    maxh_mm: dict[str, float]
    seconds: float

    def rest_points(self) -> np.ndarray:
        """(nv, 3) positions of the mesh vertices in the reference geometry (mm): a deformation
        set on the mesh (the nonlinear inflation's imperfection) is not in them."""
        return np.array([p.p for p in self.mesh.ngmesh.Points()])[: self.mesh.nv]

    @property
    def surface(self) -> BodyGeometry:  # the shell post-processing reads z_bottom/z_top here
        return self.geometry

    @property
    def thickness_mm(self) -> dict[str, float]:
        """Wall thickness under every face (cylinder h_ij, plate t, wall a): for the VTU/picture."""
        out = {}
        for name in self.mesh.GetBoundaries():
            if name.startswith(("cyl_", "pore_")):
                i, j = (int(s) for s in name.split("_")[1:])
                out[name] = self.geometry.h_cells[(i, j)]
            elif name.endswith(("bottom", "top")):
                out[name] = self.geometry.t
            else:
                out[name] = self.geometry.a
        return out


def body_geometry(design: Design, periodic: bool = False) -> BodyGeometry:
    """The named body solid of ``design`` (or its 2 x 2 periodic supercell)."""
    d, t, L, a = design.d, design.t, design.L, design.a
    top = L + 2 * t
    if periodic:
        rows = cols = 2
        lo, hi = (0.0, 0.0), (2 * d, 2 * d)
        outer = (lo, hi)
        h_cells = {(i, j): design.h[0][0] for i in range(2) for j in range(2)}
    else:
        rows, cols = design.rows, design.cols
        lo, hi = (0.0, 0.0), (cols * d, rows * d)
        outer = ((-a, -a), (hi[0] + a, hi[1] + a))
        h_cells = {(c.row, c.col): c.h for c in design.cells}
    block = occ.Box(occ.Pnt(outer[0][0], outer[0][1], 0.0), occ.Pnt(outer[1][0], outer[1][1], top))
    centres = {(i, j): ((j + 0.5) * d, (i + 0.5) * d) for i in range(rows) for j in range(cols)}
    pore_tools = [
        occ.Cylinder(occ.Pnt(x, y, -1.0), occ.Z, r=design.R - h_cells[k] / 2, h=top + 2.0)
        for k, (x, y) in centres.items()
    ]
    tube_tools = [
        occ.Cylinder(occ.Pnt(x, y, t - 1.0), occ.Z, r=design.R + h_cells[k] / 2, h=L + 2.0)
        for k, (x, y) in centres.items()
    ]
    cavity = occ.Box(occ.Pnt(lo[0], lo[1], t), occ.Pnt(hi[0], hi[1], t + L)) - occ.Glue(tube_tools)
    body = block - occ.Glue(pore_tools) - cavity
    solids = body.solids
    if len(solids) != 1:
        raise StageError(f"{design.name}: the solid FE geometry has {len(solids)} solids, expected one")
    shape = solids[0]
    for face in shape.faces:
        face.name = _classify(face, outer, lo, hi, t, top, d, periodic)
    if periodic:
        _identify_periodic(shape, hi)
    return BodyGeometry(shape, rows, cols, d, t, L, hi if periodic else None, h_cells, a)


def _classify(face, outer, lo, hi, t: float, top: float, d: float, periodic: bool) -> str:
    (x0, y0, za), (x1, y1, zb) = face.bounding_box
    if abs(zb - za) < _EPS:
        for z, name in ((0.0, "outer_bottom"), (top, "outer_top"), (t, "plate_bottom")):
            if abs(za - z) < _EPS:
                return name
        return "plate_top"
    for axis, (u0, u1) in ((0, (x0, x1)), (1, (y0, y1))):
        if abs(u1 - u0) < _EPS:
            tag = "xy"[axis]
            if periodic:
                return f"periodic_{tag}min" if abs(u0 - lo[axis]) < _EPS else f"periodic_{tag}max"
            if abs(u0 - outer[0][axis]) < _EPS:
                return f"outer_{tag}min"
            if abs(u0 - outer[1][axis]) < _EPS:
                return f"outer_{tag}max"
            return f"wall_{tag}min" if abs(u0 - lo[axis]) < _EPS else f"wall_{tag}max"
    kind = "pore" if (zb - za) > top - _EPS else "cyl"  # pores run the full height
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return f"{kind}_{int(cy // d)}_{int(cx // d)}"


def _identify_periodic(shape, hi) -> None:
    """Identify every face at x = 0 with its partner at x = Wx (and y likewise)."""
    for axis, tag, shift in ((0, "x", occ.X), (1, "y", occ.Y)):
        trafo = occ.gp_Trsf.Translation(hi[axis] * shift)
        lows = [f for f in shape.faces if f.name == f"periodic_{tag}min"]
        highs = [f for f in shape.faces if f.name == f"periodic_{tag}max"]
        if len(lows) != len(highs) or not lows:
            raise StageError(f"periodic solid cell: {len(lows)} faces at {tag} = 0, {len(highs)} opposite")
        for f in lows:
            key = f.bounding_box[0][2]
            partner = min(highs, key=functools.partial(_z_distance, z=key))
            f.Identify(partner, f"periodic_{tag}", occ.IdentificationType.PERIODIC, trafo)


def netgen_mesh(design: Design, level: str = "default", periodic: bool = False):
    """The straight-sided netgen tetrahedral mesh of the body at ``level``: (geometry, netgen mesh,
    sizes). Shared by the NGSolve solid model and the deck writer, so both see the same mesh."""
    geo = body_geometry(design, periodic)
    maxh = solid_maxh(design, level)
    for face in geo.shape.faces:
        kind = face.name.split("_")[0]
        if kind in ("cyl", "pore"):
            face.maxh = maxh["cyl"]
        else:
            face.maxh = maxh["plate"] if face.name.endswith(("bottom", "top")) else maxh["wall"]
    ngmesh = OCCGeometry(geo.shape).GenerateMesh(maxh=max(maxh["plate"], maxh["wall"]), grading=0.4)
    return geo, ngmesh, maxh


def mesh_body(
    design: Design, level: str = "default", periodic: bool = False, order: int | None = None
) -> SolidMesh:
    """Tetrahedral mesh of the body at ``level`` (sizes from the fidelity table), curved to the
    displacement order so cylinders are exact to that order."""
    start = time.perf_counter()
    geo, ngmesh, maxh = netgen_mesh(design, level, periodic)
    order = order or solid_fidelity_table()[level]["order"]
    mesh = ngs.Mesh(ngmesh)
    mesh.Curve(max(order, 2))
    return SolidMesh(mesh, geo, order, maxh, time.perf_counter() - start)


__all__ = [
    "CAVITY",
    "SUPPORTS",
    "BodyGeometry",
    "SolidMesh",
    "body_geometry",
    "mesh_body",
    "netgen_mesh",
    "solid_fidelity_table",
    "solid_maxh",
]


def _z_distance(face, z: float) -> float:
    """How far the lowest corner of ``face``'s box lies from height ``z`` (mm)."""
    return abs(face.bounding_box[0][2] - z)
