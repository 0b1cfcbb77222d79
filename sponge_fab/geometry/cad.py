"""The body as an exact CadQuery (OCC B-rep) solid, for STEP: two booleans in all.

* the block with its pores: one planar face (outer rectangle with every pore as an inner wire),
  extruded once;
* the cavity: one face (array rectangle with every cylinder's outer circle as an inner wire),
  extruded once and added as the block's inner shell (:func:`with_void`; no boolean: it lies
  wholly inside the block);
* the inlet fitting revolved and fused, the passage revolved and cut (both local to the wall).

The number of booleans does not depend on the number of cells, so the cost grows about linearly.
"""

from __future__ import annotations

import cadquery as cq
from OCP.BRep import BRep_Builder
from OCP.TopoDS import TopoDS_Solid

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
    origin, axis = cq.Vector(*frame.origin), cq.Vector(*frame.axis)
    radial = cq.Vector(0, 0, 1)  # the axis is horizontal, so +z is a radial direction
    pts = [origin + radial * r + axis * s for r, s in profile.half_section()]
    wire = cq.Wire.makePolygon(pts, close=True)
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
    block = with_void(block_with_pores(design), cavity(design))
    shape = block.fuse(fitting(design)).cut(passage(design))
    solids = shape.Solids()
    if len(solids) != 1:
        raise StageError(f"{design.name}: the CAD kernel returned {len(solids)} solids, expected one")
    return solids[0]


def with_void(outer: cq.Solid, void: cq.Solid) -> cq.Solid:
    """``outer`` with ``void`` as an internal cavity, built as a solid of two shells (the outer
    one, and the void's reversed) instead of a boolean cut: valid because the void lies strictly
    inside ``outer`` and touches none of its faces, and it costs nothing however many holes the
    faces carry."""
    builder = BRep_Builder()
    solid = TopoDS_Solid()
    builder.MakeSolid(solid)
    builder.Add(solid, outer.Shells()[0].wrapped)
    builder.Add(solid, void.Shells()[0].wrapped.Reversed())
    return cq.Solid(solid)
