"""Mid-surface geometry of the cavity wall, as named OpenCascade faces (netgen.occ).

The model surface is the boundary of the *mid-surface cavity*: the box spanned by the plates' and
side walls' mid-planes, minus one cylinder of mid-surface radius ``R`` per cell. It is a closed
polyhedral surface with 90-degree kinks where a cylinder meets a plate and a plate meets a wall;
every edge joins exactly two faces. Faces come from one solid, so their orientation is consistent:
each face's normal points out of the cavity (into a pore, out of a plate, out of a wall).

Face names are the contract with the solver (see :data:`REGION_PATTERNS`):
``cyl_i_j`` (row i, col j), ``plate_bottom``, ``plate_top``, ``wall_xmin``, ``wall_xmax``,
``wall_ymin``, ``wall_ymax``. Lengths are in mm.
"""

from __future__ import annotations

from dataclasses import dataclass

from netgen import occ

from sponge_fab.design import Design

REGION_PATTERNS = {"cylinders": "cyl_.*", "plates": "plate_.*", "walls": "wall_.*"}
_EPS = 1e-6


@dataclass(frozen=True)
class MidSurface:
    """Named faces of a mid-surface model and the geometric frame they live in (mm).

    ``z_bottom``/``z_top`` are the plate mid-planes; ``period`` is (Wx, Wy) for a periodic
    supercell (its faces at x = 0, Wx and y = 0, Wy are identified), ``None`` otherwise.
    """

    shape: occ.TopoDS_Shape
    thickness_mm: dict[str, float]
    z_bottom: float
    z_top: float
    period: tuple[float, float] | None = None


def cell_name(row: int, col: int) -> str:
    """Region name of the cylinder of cell (row, col)."""
    return f"cyl_{row}_{col}"


def cavity_surface(design: Design, periodic: bool = False) -> MidSurface:
    """Closed mid-surface of the whole array (``periodic=False``) or of a 2 x 2 periodic supercell
    of the design's first cell (``periodic=True``: no side walls, plates identified across x, y).
    """
    d, R, t = design.d, design.R, design.t
    z0, z1 = t / 2, t + design.L + t / 2
    if periodic:
        rows = cols = 2
        lo = (0.0, 0.0)
        hi = (2 * d, 2 * d)
        h_cells = {(i, j): design.h[0][0] for i in range(2) for j in range(2)}
    else:
        rows, cols = design.rows, design.cols
        lo = (-design.a / 2, -design.a / 2)
        hi = (cols * d + design.a / 2, rows * d + design.a / 2)
        h_cells = {(c.row, c.col): c.h for c in design.cells}
    box = occ.Box(occ.Pnt(lo[0], lo[1], z0), occ.Pnt(hi[0], hi[1], z1))
    holes = [
        occ.Cylinder(occ.Pnt((j + 0.5) * d, (i + 0.5) * d, z0 - 1.0), occ.Z, r=R, h=z1 - z0 + 2.0)
        for i in range(rows)
        for j in range(cols)
    ]
    cavity = box - (occ.Glue(holes) if len(holes) > 1 else holes[0])
    thickness: dict[str, float] = {"plate_bottom": t, "plate_top": t}
    faces = []
    for face in cavity.faces:
        name = _classify(face, lo, hi, z0, d)
        if name.startswith("wall_"):
            if periodic:
                continue
            thickness[name] = design.a
        elif name.startswith("cyl_"):
            row, col = (int(s) for s in name.split("_")[1:])
            thickness[name] = h_cells[(row, col)]
        face.name = name
        faces.append(face)
    shape = occ.Glue(faces)
    if periodic:
        _identify_periodic(shape, hi, (z0, z1))
    return MidSurface(shape, thickness, z0, z1, (hi[0], hi[1]) if periodic else None)


def _classify(face, lo, hi, z0: float, d: float) -> str:
    (x0, y0, za), (x1, y1, zb) = face.bounding_box
    if abs(x1 - x0) < _EPS:
        return "wall_xmin" if abs(x0 - lo[0]) < _EPS else "wall_xmax"
    if abs(y1 - y0) < _EPS:
        return "wall_ymin" if abs(y0 - lo[1]) < _EPS else "wall_ymax"
    if abs(zb - za) < _EPS:
        return "plate_bottom" if abs(za - z0) < _EPS else "plate_top"
    cx, cy, _ = face.center
    return cell_name(int(cy // d), int(cx // d))


def _identify_periodic(shape, hi, zs) -> None:
    """Identify the plate edges at x = 0 with x = Wx and y = 0 with y = Wy (periodic meshing)."""
    for axis, name, shift in ((0, "periodic_x", occ.X), (1, "periodic_y", occ.Y)):
        trafo = occ.gp_Trsf.Translation(hi[axis] * shift)
        for z in zs:
            lo_e = _edges_at(shape, axis, 0.0, z)
            hi_e = _edges_at(shape, axis, hi[axis], z)
            if len(lo_e) != 1 or len(hi_e) != 1:
                raise RuntimeError(f"periodic supercell: expected one plate edge at {name}, z = {z}")
            lo_e[0].Identify(hi_e[0], name, occ.IdentificationType.PERIODIC, trafo)


def _edges_at(shape, axis: int, value: float, z: float) -> list:
    out = []
    for e in shape.edges:
        (a0, a1) = (e.bounding_box[0][axis], e.bounding_box[1][axis])
        if abs(a0 - value) < _EPS and abs(a1 - value) < _EPS and abs(e.center[2] - z) < _EPS:
            out.append(e)
    return out


def tube_surface(R: float, length: float) -> MidSurface:
    """A plain open tube (axis z, from z = 0 to ``length``) with its end circles named
    ``end_bottom`` and ``end_top``: the closed-form test object. Thickness is set by the caller.
    """
    cyl = occ.Cylinder(occ.Pnt(0, 0, 0), occ.Z, r=R, h=length)
    face = next(f for f in cyl.faces if f.bounding_box[1][2] - f.bounding_box[0][2] > _EPS)
    face.name = "tube"
    for e in face.edges:
        (_, _, za), (_, _, zb) = e.bounding_box
        if abs(zb - za) < _EPS:
            e.name = "end_bottom" if za < length / 2 else "end_top"
    return MidSurface(face, {"tube": 0.0}, 0.0, length)
