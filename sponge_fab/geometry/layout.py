"""Where everything of the body sits: numbers only, shared by the mesh and the CAD builders.

Coordinates (docs/conventions.md): the cell array covers ``0..cols*d`` (x) by ``0..rows*d`` (y),
the side walls stand outside it (``-a..0`` and ``cols*d..cols*d + a``), the body spans
``z = 0 .. L + 2t``. The inlet boss stands out of the outer face of the chosen side wall, so the
body's bounding box is the walled block plus ``inlet.boss_length`` on the inlet side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sponge_fab.design import Design

# Largest distance (mm) between a true circle and its tessellating polygon (chordal deviation).
# 0.005 mm keeps a R = 10 mm cylinder's area within 0.05 % of the circle.
CHORD_TOL_MM = 0.005
MIN_SEGMENTS = 64
MAX_SEGMENTS = 1024


@dataclass(frozen=True)
class Pore:
    """One cell's cylinder: centre (mm), inner (pore) and outer radius (mm)."""

    row: int
    col: int
    x: float
    y: float
    r_in: float
    r_out: float


@dataclass(frozen=True)
class InletFrame:
    """The inlet axis: ``origin`` on the outer face of the side wall, ``axis`` the outward normal.

    ``s`` runs along ``axis`` from the wall's outer face (s = 0) outwards; the wall's inner face
    (the cavity boundary) is at ``s = -a``.
    """

    origin: tuple[float, float, float]
    axis: tuple[float, float, float]


def pores(design: Design) -> list[Pore]:
    """Every cell's cylinder, row by row (radii R -/+ h_ij/2, mm)."""
    return [Pore(c.row, c.col, c.x, c.y, design.R - c.h / 2, design.R + c.h / 2) for c in design.cells]


def array_size(design: Design) -> tuple[float, float]:
    """Size (x, y) in mm of the cell array, the cavity's footprint inside the side walls."""
    return design.cols * design.d, design.rows * design.d


def inlet_frame(design: Design) -> InletFrame:
    """The inlet's axis: on the chosen side wall's outer face, at its centre + offset, at the
    cavity mid-height + ``inlet.z``."""
    inlet = design.inlet
    wx, wy = array_size(design)
    z = design.t + design.L / 2 + inlet.z
    a = design.a
    origin, axis = {
        "-x": ((-a, wy / 2 + inlet.offset, z), (-1.0, 0.0, 0.0)),
        "+x": ((wx + a, wy / 2 + inlet.offset, z), (1.0, 0.0, 0.0)),
        "-y": ((wx / 2 + inlet.offset, -a, z), (0.0, -1.0, 0.0)),
        "+y": ((wx / 2 + inlet.offset, wy + a, z), (0.0, 1.0, 0.0)),
    }[inlet.side]
    return InletFrame(origin, axis)


def body_bounds(design: Design) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Bounding box (min corner, max corner) in mm: the walled block plus the inlet boss."""
    wx, wy = array_size(design)
    lo = [-design.a, -design.a, 0.0]
    hi = [wx + design.a, wy + design.a, design.L + 2 * design.t]
    side = design.inlet.side
    k = 0 if side.endswith("x") else 1
    if side.startswith("-"):
        lo[k] -= design.inlet.boss_length
    else:
        hi[k] += design.inlet.boss_length
    return (lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2])


def cavity_gap(design: Design) -> float:
    """Smallest clearance (mm) between a cylinder's outer face and a side wall or a neighbour."""
    return min(design.d / 2 - p.r_out for p in pores(design))


def segments(radius_mm: float, tol_mm: float = CHORD_TOL_MM) -> int:
    """Segments of a polygon whose chords stay within ``tol_mm`` of a circle of ``radius_mm``;
    a multiple of 4 (so the polygon has vertices on both axes), clamped to 64..1024."""
    if tol_mm >= radius_mm:
        n = MIN_SEGMENTS
    else:
        n = math.ceil(math.pi / math.acos(1.0 - tol_mm / radius_mm))
    n = 4 * math.ceil(n / 4)
    return max(MIN_SEGMENTS, min(MAX_SEGMENTS, n))
