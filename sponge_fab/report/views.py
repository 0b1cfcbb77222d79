"""The report's interactive 3-D views, made from the stages' results (see
:mod:`sponge_fab.report.interactive` for how they are drawn)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

from sponge_fab.design import Design
from sponge_fab.report.figures import PALETTE, exploded_layout, label_anchor
from sponge_fab.report.interactive import MeshPart, ShapeSet, parts_view, shapes_view


def body_view(design: Design, body) -> str:
    """The body (a manifold3d solid) cut at mid-depth, with a button to show it whole."""
    from sponge_fab.geometry.mesh import to_trimesh

    lo_y, hi_y = body.bounding_box()[1], body.bounding_box()[4]
    cut = to_trimesh(body.trim_by_plane((0.0, 1.0, 0.0), 0.5 * (lo_y + hi_y)))
    parts = [
        MeshPart("body, cut at mid-depth", cut, "#e08a3c"),
        MeshPart("body", to_trimesh(body), "#e08a3c", visible=False),
    ]
    return parts_view(
        "view-body",
        f"{design.name}: body (drag to turn, scroll the page as usual)",
        parts,
        toggles=[("cut-away", [True, False]), ("whole body", [False, True])],
    )


def molds_view(
    design: Design, parts: Sequence[tuple[str, str, tuple[float, float, float], trimesh.Trimesh]]
) -> str:
    """The mold parts exploded as in the static picture, each one labelled."""
    laid = exploded_layout(parts)
    shown = [
        MeshPart(name, m, PALETTE[k % len(PALETTE)], anchor=label_anchor(m))
        for k, (name, m) in enumerate(laid)
    ]
    return parts_view("view-molds", f"{design.name}: mold parts, exploded", shown)


def modes_view(result, run) -> str:
    """Every computed FE mode shape on the cylinder walls, with a mode selector and a scale
    slider (``result`` an FEResult, ``run`` the ModelRun that produced it)."""
    from sponge_fab.solve.output import cylinder_surface, radius

    points, tris = cylinder_surface(run)
    used = np.unique(tris)
    remap = np.full(len(points), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    shapes = []
    for k, m in enumerate(result.modes):
        disp = run.vertex_modes(k)[used]
        disp = disp / (np.linalg.norm(disp, axis=1).max() or 1.0)
        shapes.append((f"{k + 1}: {m.pcr_kpa:.3f} kPa, {m.pattern}, n = {m.n}", disp))
    r = radius(run)
    shape_set = ShapeSet(points[used], remap[tris], tuple(shapes), scale_mm=0.25 * r, max_scale_mm=1.0 * r)
    return shapes_view(
        "view-modes", f"{result.design}: FE mode shapes (cylinder walls; colour |u|)", shape_set, what="mode"
    )
