"""The body as an exact CadQuery (OCC B-rep) solid, for STEP: three booleans in all.

* the block with its pores: one planar face (outer rectangle with every pore as an inner wire),
  extruded once;
* the cavity: one face (array rectangle with every cylinder's outer circle as an inner wire),
  extruded once and cut once: it lies wholly inside the block, so OCC finds no intersections;
* the inlet fitting revolved and fused, the passage revolved and cut (both local to the wall).

The number of booleans does not depend on the number of cells, so the cost grows about linearly.
"""

from __future__ import annotations

import cadquery as cq

from sponge_fab.design import Design
from sponge_fab.errors import StageError
from sponge_fab.geometry.inlet import Profile, fitting_tool, passage_tool
from sponge_fab.geometry.layout import InletFrame, array_size, inlet_frame, pores


def _rect_wire(x0: float, y0: float, x1: float, y1: float, z: float = 0.0) -> cq.Wire:
    pts = [cq.Vector(x0, y0, z), cq.Vector(x1, y0, z), cq.Vector(x1, y1, z), cq.Vector(x0, y1, z)]
    return cq.Wire.makePolygon(pts, close=True)


def _circle_wire(x: float, y: float, r: float, z: float = 0.0) -> cq.Wire:
    return cq.Wire.assembleEdges([cq.Edge.makeCircle(r, cq.Vector(x, y, z), cq.Vector(0, 0, 1))])


def block_with_pores(design: Design) -> cq.Solid:
    """The walled block (mm) with every pore (radius R - h_ij/2) through its full height."""
    wx, wy = array_size(design)
    a = design.a
    holes = [_circle_wire(p.x, p.y, p.r_in) for p in pores(design)]
    face = cq.Face.makeFromWires(_rect_wire(-a, -a, wx + a, wy + a), holes)
    return cq.Solid.extrudeLinear(face, cq.Vector(0, 0, design.L + 2 * design.t))


def cavity(design: Design) -> cq.Solid:
    """The air cavity (mm) between the plates, around the cylinders (the bore not included)."""
    wx, wy = array_size(design)
    z = design.t
    holes = [_circle_wire(p.x, p.y, p.r_out, z) for p in pores(design)]
    face = cq.Face.makeFromWires(_rect_wire(0.0, 0.0, wx, wy, z), holes)
    return cq.Solid.extrudeLinear(face, cq.Vector(0, 0, design.L))


def _revolve(profile: Profile, frame: InletFrame) -> cq.Solid:
    """Revolve r(s) about the inlet axis, built directly in the body's frame (no placement
    transform, so every face stays free of OCC locations and keeps its STEP name)."""
    pts = [(0.0, profile.points[0][0])] + [(r, s) for s, r in profile.points]
    pts.append((0.0, profile.points[-1][0]))
    # drop repeated points (a step in r(s) is two points at one s, never two equal points)
    clean = [pts[0]] + [p for q, p in zip(pts, pts[1:], strict=False) if p != q]
    origin, axis = cq.Vector(*frame.origin), cq.Vector(*frame.axis)
    radial = cq.Vector(0, 0, 1)  # the axis is horizontal, so +z is a radial direction
    wire = cq.Wire.makePolygon([origin + radial * r + axis * s for r, s in clean], close=True)
    return cq.Solid.revolve(wire, [], 360.0, origin, origin + axis)


def fitting(design: Design) -> cq.Solid:
    """The boss with its barb or socket (passage not cut), reaching ``a/2`` into the wall."""
    return _revolve(fitting_tool(design), inlet_frame(design))


def passage(design: Design) -> cq.Solid:
    """The air passage: bore through the side wall (a little into the cavity) and the fitting."""
    return _revolve(passage_tool(design), inlet_frame(design))


def body_solid(design: Design) -> cq.Solid:
    """The whole elastomer body as one exact solid (mm). Raises :class:`StageError` if OCC does
    not return exactly one solid (its validity is checked by
    :func:`sponge_fab.export.check_solid` before anything is written)."""
    shape = block_with_pores(design).cut(cavity(design)).fuse(fitting(design)).cut(passage(design))
    solids = shape.Solids()
    if len(solids) != 1:
        raise StageError(f"{design.name}: the CAD kernel returned {len(solids)} solids, expected one")
    return solids[0]


def face_names(design: Design, solid: cq.Solid) -> dict[str, list[cq.Face]]:
    """Name the faces of :func:`body_solid`: ``pore_r{i}_c{j}`` (a pore's bore),
    ``shell_r{i}_c{j}`` (a cylinder wall's face towards the cavity), ``cavity`` (the rest of the
    cavity's boundary), ``outside`` (the block's outer faces) and ``inlet`` (the fitting and the
    passage). Returns name -> faces."""
    wx, wy = array_size(design)
    height = design.L + 2 * design.t
    by_cell = {(p.row, p.col): p for p in pores(design)}
    tol = 1e-6 * max(wx, wy, height)
    names: dict[str, list[cq.Face]] = {}
    for face in solid.Faces():
        names.setdefault(_face_name(face, design, by_cell, wx, wy, height, tol), []).append(face)
    return names


def _face_name(face: cq.Face, design: Design, by_cell: dict, wx: float, wy: float, height: float,
               tol: float) -> str:
    kind = face.geomType()
    if kind == "CYLINDER":
        cyl = face._geomAdaptor().Cylinder()
        axis, loc, r = cyl.Axis().Direction(), cyl.Location(), cyl.Radius()
        if abs(abs(axis.Z()) - 1.0) < 1e-9:
            cell = (round(loc.Y() / design.d - 0.5), round(loc.X() / design.d - 0.5))
            pore = by_cell.get(cell)
            if pore is not None and abs(r - pore.r_in) < tol:
                return f"pore_r{cell[0]}_c{cell[1]}"
            if pore is not None and abs(r - pore.r_out) < tol:
                return f"shell_r{cell[0]}_c{cell[1]}"
        return "inlet"
    if kind != "PLANE":
        return "inlet"
    c = face.Center()
    n = face.normalAt(c)
    if abs(abs(n.z) - 1.0) < 1e-9:
        if abs(c.z) < tol or abs(c.z - height) < tol:
            return "outside"
        return "cavity"
    inner = (abs(c.x) < tol or abs(c.x - wx) < tol or abs(c.y) < tol or abs(c.y - wy) < tol)
    outer = (abs(c.x + design.a) < tol or abs(c.x - wx - design.a) < tol
             or abs(c.y + design.a) < tol or abs(c.y - wy - design.a) < tol)
    if inner and design.t - tol < c.z < design.t + design.L + tol:
        return "cavity"
    if outer:
        return "outside"
    return "inlet"
