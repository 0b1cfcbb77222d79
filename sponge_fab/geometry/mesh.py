"""The body as a manifold3d mesh solid (for STL and 3MF): profiles built once, extruded once.

* the block with its pores: one cross-section (outer rectangle with every pore as a hole),
  extruded once over the full height;
* the cavity: one cross-section (the array rectangle with every cylinder's outer circle as a
  hole), extruded once over ``L`` and subtracted once; it lies wholly inside the block, so the
  boolean has nothing to intersect;
* the inlet: the fitting's profile revolved and added, the passage revolved and subtracted.

So the cost grows linearly with the number of cells. Circles are inscribed polygons whose
segment count comes from the chordal tolerance (:func:`~sponge_fab.geometry.layout.segments`).
"""

from __future__ import annotations

import math

import manifold3d as mf
import numpy as np
import trimesh

from sponge_fab.design import Design
from sponge_fab.geometry.inlet import Profile, fitting_tool, passage_tool
from sponge_fab.geometry.layout import (
    CHORD_TOL_MM,
    InletFrame,
    array_size,
    inlet_frame,
    pores,
    segments,
)
from sponge_fab.geometry.manifold_api import section


def circle(x: float, y: float, r: float, n: int) -> np.ndarray:
    """An inscribed ``n``-gon of radius ``r`` (mm) around (x, y), counter-clockwise, one vertex
    on +x."""
    theta = 2.0 * math.pi * np.arange(n) / n
    return np.column_stack((x + r * np.cos(theta), y + r * np.sin(theta)))


def rectangle(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """The rectangle [x0, x1] x [y0, y1], counter-clockwise."""
    return np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], dtype=float)


def _section(outline: np.ndarray, holes: list[np.ndarray]) -> mf.CrossSection:
    return section([outline, *holes], even_odd=True)


def block_with_pores(design: Design, tol_mm: float = CHORD_TOL_MM) -> mf.Manifold:
    """The walled block (mm) with every pore (radius R - h_ij/2) through its full height."""
    wx, wy = array_size(design)
    a = design.a
    holes = [circle(p.x, p.y, p.r_in, segments(p.r_out, tol_mm)) for p in pores(design)]
    section = _section(rectangle(-a, -a, wx + a, wy + a), holes)
    return mf.Manifold.extrude(section, design.L + 2 * design.t)


def cavity(design: Design, tol_mm: float = CHORD_TOL_MM) -> mf.Manifold:
    """The air cavity (mm) between the plates, around the cylinders (the bore not included)."""
    wx, wy = array_size(design)
    holes = [circle(p.x, p.y, p.r_out, segments(p.r_out, tol_mm)) for p in pores(design)]
    section = _section(rectangle(0.0, 0.0, wx, wy), holes)
    return mf.Manifold.extrude(section, design.L).translate((0.0, 0.0, design.t))


def _revolve(profile: Profile, n: int) -> mf.Manifold:
    """Revolve r(s) about the local z axis (z = s)."""
    return mf.Manifold.revolve(section([np.array(profile.half_section())]), n)


def _place(solid: mf.Manifold, frame: InletFrame) -> mf.Manifold:
    """Carry a solid from the inlet's local frame (z = s along the axis) into the body's."""
    axis = np.array(frame.axis)
    e1 = np.array((0.0, 0.0, 1.0))
    e2 = np.cross(axis, e1)
    m = np.column_stack((e1, e2, axis, np.array(frame.origin)))
    return solid.transform(m)


def fitting(design: Design, tol_mm: float = CHORD_TOL_MM) -> mf.Manifold:
    """The boss with its barb or socket (solid, passage not cut), reaching ``a/2`` into the wall."""
    prof = fitting_tool(design)
    return _place(_revolve(prof, segments(prof.max_radius(), tol_mm)), inlet_frame(design))


def passage(design: Design, tol_mm: float = CHORD_TOL_MM) -> mf.Manifold:
    """The air passage: bore through the side wall (a little into the cavity) and the fitting."""
    prof = passage_tool(design)
    return _place(_revolve(prof, segments(prof.max_radius(), tol_mm)), inlet_frame(design))


def body_manifold(design: Design, tol_mm: float = CHORD_TOL_MM) -> mf.Manifold:
    """The whole elastomer body as one manifold solid (mm)."""
    body = block_with_pores(design, tol_mm) - cavity(design, tol_mm)
    body = body + fitting(design, tol_mm)
    return body - passage(design, tol_mm)


def to_trimesh(solid: mf.Manifold) -> trimesh.Trimesh:
    """The manifold's triangles as a :class:`trimesh.Trimesh` (float64 vertices, mm)."""
    mesh = solid.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(vertices=verts, faces=faces, process=False)


def body_mesh(design: Design, tol_mm: float = CHORD_TOL_MM) -> trimesh.Trimesh:
    """The body as a triangle mesh (mm): watertight, outward-wound, one shell."""
    return to_trimesh(body_manifold(design, tol_mm))


def cavity_mesh(design: Design, tol_mm: float = CHORD_TOL_MM) -> trimesh.Trimesh:
    """The cavity as a closed triangle mesh (mm), e.g. for a mold core."""
    return to_trimesh(cavity(design, tol_mm))
