"""Names for the faces of the exact body (:func:`~sponge_fab.geometry.cad.body_solid`), found from
their geometry: they become the STEP file's named faces, and let tests and later stages pick a
cell's pore or wall by name."""

from __future__ import annotations

import cadquery as cq

from sponge_fab.design import Design
from sponge_fab.geometry.layout import Pore, array_size, pores


def face_names(design: Design, solid: cq.Solid) -> dict[str, list[cq.Face]]:
    """Name the faces of the body: ``pore_r{i}_c{j}`` (a pore's bore), ``shell_r{i}_c{j}`` (a
    cylinder wall's face towards the cavity), ``cavity`` (the rest of the cavity's boundary),
    ``outside`` (the block's outer faces) and ``inlet`` (the fitting and the passage).
    Returns name -> faces."""
    by_cell = {(p.row, p.col): p for p in pores(design)}
    names: dict[str, list[cq.Face]] = {}
    for face in solid.Faces():
        names.setdefault(_name(face, design, by_cell), []).append(face)
    return names


def _name(face: cq.Face, design: Design, by_cell: dict[tuple[int, int], Pore]) -> str:
    wx, wy = array_size(design)
    height = design.L + 2 * design.t
    tol = 1e-6 * max(wx, wy, height)
    kind = face.geomType()
    if kind == "CYLINDER":
        cyl = face._geomAdaptor().Cylinder()
        if abs(abs(cyl.Axis().Direction().Z()) - 1.0) > 1e-9:
            return "inlet"  # a horizontal cylinder: boss, barb or passage
        loc, r = cyl.Location(), cyl.Radius()
        row, col = round(loc.Y() / design.d - 0.5), round(loc.X() / design.d - 0.5)
        pore = by_cell.get((row, col))
        if pore is not None and abs(r - pore.r_in) < tol:
            return f"pore_r{row}_c{col}"
        if pore is not None and abs(r - pore.r_out) < tol:
            return f"shell_r{row}_c{col}"
        return "inlet"
    if kind != "PLANE":
        return "inlet"  # the barb's cone
    c = face.Center()
    if abs(abs(face.normalAt(c).z) - 1.0) < 1e-9:  # horizontal: a plate's face
        return "outside" if abs(c.z) < tol or abs(c.z - height) < tol else "cavity"
    a = design.a
    if any(abs(v) < tol for v in (c.x, c.x - wx, c.y, c.y - wy)):
        return "cavity"  # a side wall's inner face
    if any(abs(v) < tol for v in (c.x + a, c.x - wx - a, c.y + a, c.y - wy - a)):
        return "outside"
    return "inlet"  # the boss's and barb's annular faces
